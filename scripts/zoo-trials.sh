#!/usr/bin/env bash
# The simulated trial tables of docs/zoo.md with the shipped zoo: 100 trials per method and
# seed, dense and stacked scenes of 10 objects at 160x120, the default opening policy
# (predicted + 2 cm), and the opening-policy comparison.
#   bash scripts/zoo-trials.sh [OUT] [v1|v2]
# v1 (default): clutter-v1's target rule and look (any seen target, SAPIEN's default shaders,
# scenes settled here: --targets seen --shader default --seed S; the oracle rehearses its
# grasp since #27, so its v1 numbers are not reproduced). v2: clutter-v2's stored trial
# scenes (--scenes clutter-v2:dense-sS, the same start states on every machine) with the
# default protocol; the opening comparison and viewpoint runs are v1's only.
set -euo pipefail
OUT=${1:-runs/zoo-trials}
PROTOCOL=${2:-v1}
SEMGRASP=${SEMGRASP:-.venv/bin/semgrasp}
run() { $SEMGRASP sim grasp --trials 100 --workers 2 --quiet "$@"; }
scenes() {  # the options that pick the trials of preset $1, seed $2
  if [ "$PROTOCOL" = v2 ]; then echo "--scenes clutter-v2:$1-s$2"
  else echo "--targets seen --shader default --preset $1 --seed $2"; fi
}
for seed in 0 1; do
  for method in oracle mask-grcnn gt-mask-grcnn box-grcnn gt-box-grcnn grcnn ssd-grcnn yolo-gg rem; do
    run --method $method $(scenes dense $seed) --out "$OUT/dense-s$seed-$method.json"
  done
  for method in oracle mask-grcnn; do
    run --method $method $(scenes stacked $seed) --out "$OUT/stacked-s$seed-$method.json"
  done
done
[ "$PROTOCOL" = v2 ] && exit 0
for opening in predicted full; do
  for method in oracle gt-mask-grcnn mask-grcnn; do
    run --method $method $(scenes dense 0) --opening $opening --out "$OUT/opening-$opening-$method.json"
  done
done
$SEMGRASP sim viewpoint --trials 100 --seed 0 --workers 2 --quiet --shader default --out "$OUT/viewpoint-truth.json"
$SEMGRASP sim viewpoint --trials 100 --seed 0 --workers 2 --quiet --shader default --segmenter \
  --out "$OUT/viewpoint-zoo.json"
