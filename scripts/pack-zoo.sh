#!/usr/bin/env bash
# Pack the runs of scripts/train-zoo.sh into the shipped zoo (models/weights/) and measure the
# records of its manifest with the shipped (half-precision) files (docs/zoo.md).
#   bash scripts/pack-zoo.sh [DATA] [RUNS]
set -euo pipefail
DATA=${1:-data/clutter-v1}
RUNS=${2:-runs/zoo}
SEMGRASP=${SEMGRASP:-.venv/bin/semgrasp}
SLICE=${SLICE:-$DATA-test4}
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-2}
T="semgrasp train"
D="--data data/clutter-v1 --runs-dir runs/zoo"
SEG="--recipe quick data.size=160 'train.phases=[{epochs: 22, batch_size: 8}]'"
declare -A COMMAND=(
  [improved-deeplabv3plus]="$T seg $D --name seg-improved --model improved_deeplabv3plus $SEG"
  [deeplabv3plus-mobilenetv2]="$T seg $D --name seg-baseline --model deeplabv3plus $SEG model.options.backbone=mobilenet_v2"
  [grconvnet]="$T grasp $D --name grconvnet --recipe zoo"
  [grconvnet-blank]="$T grasp $D --name grconvnet-blank --recipe zoo-mask --mask-mode blank"
  [grconvnet-channel]="$T grasp $D --name grconvnet-channel --recipe zoo-mask --mask-mode channel data.inputs=rgbd-mask"
  [ggcnn]="$T grasp $D --name ggcnn --recipe zoo --model ggcnn 'train.phases=[{epochs: 8, batch_size: 8}]'"
  [ssdlite]="$T det $D --name ssdlite --recipe zoo"
  [rem-multitask]="$T grasp $D --name rem-multitask --recipe rem-zoo --model rem_multitask"
  [rem]="$T grasp $D --name rem --recipe rem-zoo"
)
declare -A RUN=(
  [improved-deeplabv3plus]=seg-improved [deeplabv3plus-mobilenetv2]=seg-baseline
  [grconvnet]=grconvnet [grconvnet-blank]=grconvnet-blank [grconvnet-channel]=grconvnet-channel
  [ggcnn]=ggcnn [ssdlite]=ssdlite [rem-multitask]=rem-multitask [rem]=rem
)
declare -A NOTES=()  # e.g. NOTES[name]="stopped after epoch 17 of 22"
ORDER=(improved-deeplabv3plus deeplabv3plus-mobilenetv2 grconvnet grconvnet-blank
       grconvnet-channel ggcnn ssdlite rem-multitask rem)
NAMES=${NAMES:-${ORDER[*]}}
[ -f "$SLICE/benchmark.json" ] || $SEMGRASP synth --benchmark clutter-v1 "$SLICE" --splits test --limit 4 --quiet
for name in $NAMES; do
  # best.pt: the epoch with the best val score (val is not a test split)
  $SEMGRASP zoo add "$RUNS/${RUN[$name]}/checkpoints/best.pt" --name "$name" \
    --command "${COMMAND[$name]}" --data "$DATA" --notes "${NOTES[$name]:-}"
done
LIST=$(echo $NAMES | tr ' ' ,)
$SEMGRASP zoo rescore --data "$DATA" --split test --models "$LIST" --write
$SEMGRASP zoo rescore --data "$SLICE" --split test --models "$LIST" --write
GRASP=$(for n in $NAMES; do case $n in grconvnet|ggcnn|rem|rem-multitask) echo -n "$n,";; esac; done)
if [ -n "$GRASP" ]; then
  $SEMGRASP zoo rescore --data "$DATA" --split test_iw --models "${GRASP%,}" --write
  $SEMGRASP zoo rescore --data "$DATA" --split test_ow --models "${GRASP%,}" --write
fi
$SEMGRASP zoo verify
