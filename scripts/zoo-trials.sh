#!/usr/bin/env bash
# The simulated trial tables of docs/zoo.md with the shipped zoo: 100 trials per method and
# seed, dense and stacked scenes of 10 objects at 160x120, the default opening policy
# (predicted + 2 cm), and the opening-policy comparison.
#   bash scripts/zoo-trials.sh [OUT]
set -euo pipefail
OUT=${1:-runs/zoo-trials}
SEMGRASP=${SEMGRASP:-.venv/bin/semgrasp}
run() { $SEMGRASP sim grasp --trials 100 --workers 2 --quiet "$@"; }
for seed in 0 1; do
  for method in oracle mask-grcnn gt-mask-grcnn box-grcnn gt-box-grcnn grcnn ssd-grcnn yolo-gg rem; do
    run --method $method --seed $seed --out "$OUT/dense-s$seed-$method.json"
  done
  for method in oracle mask-grcnn; do
    run --method $method --seed $seed --preset stacked --out "$OUT/stacked-s$seed-$method.json"
  done
done
for opening in predicted full; do
  for method in oracle gt-mask-grcnn mask-grcnn; do
    run --method $method --seed 0 --opening $opening --out "$OUT/opening-$opening-$method.json"
  done
done
$SEMGRASP sim viewpoint --trials 100 --seed 0 --workers 2 --quiet --out "$OUT/viewpoint-truth.json"
$SEMGRASP sim viewpoint --trials 100 --seed 0 --workers 2 --quiet --segmenter \
  --out "$OUT/viewpoint-zoo.json"
