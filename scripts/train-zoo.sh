#!/usr/bin/env bash
# Train every model of the zoo on clutter-v1, then pack each into models/weights/ (docs/zoo.md).
# Resumable: a finished run is skipped, an interrupted one continues with --resume.
#   bash scripts/train-zoo.sh [DATA] [RUNS] [QUEUE]
# DATA: the benchmark folder (made here if absent), RUNS: the runs folder, QUEUE: one of
# seg-improved, seg-baseline, a, b, c (run side by side on a 2-core machine, one thread each), or
# all (one after the other).
set -euo pipefail
DATA=${1:-data/clutter-v1}
RUNS=${2:-runs/zoo}
QUEUE=${3:-all}
SEMGRASP=${SEMGRASP:-.venv/bin/semgrasp}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
[ -f "$DATA/benchmark.json" ] || $SEMGRASP synth --benchmark clutter-v1 "$DATA" --workers 2 --quiet

train() {  # train KIND NAME ARGS...: fresh, resumed or skipped
  local kind=$1 name=$2; shift 2
  local metrics="$RUNS/$name/metrics.jsonl"
  if [ -f "$RUNS/$name/checkpoints/last.pt" ]; then
    if python3 -c "import json,sys; l=[json.loads(x) for x in open(sys.argv[1])]; sys.exit(0 if l and l[-1]['epoch']==l[-1]['epochs'] else 1)" "$metrics" 2>/dev/null; then
      echo "done: $name"; return
    fi
    $SEMGRASP train "$kind" --name "$name" --runs-dir "$RUNS" --resume
  else
    rm -rf "${RUNS:?}/$name"
    $SEMGRASP train "$kind" --data "$DATA" --name "$name" --runs-dir "$RUNS" "$@"
  fi
}

SEG=(--recipe quick data.size=160 'train.phases=[{epochs: 22, batch_size: 8}]')
seg_improved() { train seg seg-improved "${SEG[@]}" --model improved_deeplabv3plus; }
seg_baseline() {
  train seg seg-baseline "${SEG[@]}" --model deeplabv3plus model.options.backbone=mobilenet_v2
}
queue_a() {
  train grasp grconvnet --recipe zoo
  train grasp grconvnet-blank --recipe zoo-mask --mask-mode blank
  train grasp ggcnn --recipe zoo --model ggcnn 'train.phases=[{epochs: 8, batch_size: 8}]'
}
queue_b() {
  train grasp grconvnet-channel --recipe zoo-mask --mask-mode channel data.inputs=rgbd-mask
  train det ssdlite --recipe zoo
  train grasp rem-multitask --recipe rem-zoo --model rem_multitask
}
queue_c() {
  train grasp rem --recipe rem-zoo
}
case $QUEUE in
  seg-improved) seg_improved ;;
  seg-baseline) seg_baseline ;;
  a) queue_a ;;
  b) queue_b ;;
  c) queue_c ;;
  all) seg_improved; seg_baseline; queue_a; queue_b; queue_c ;;
  *) echo "QUEUE: seg-improved, seg-baseline, a, b, c or all" >&2; exit 2 ;;
esac
