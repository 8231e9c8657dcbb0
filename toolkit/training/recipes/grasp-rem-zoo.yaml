# The zoo's REM (single- and multi-task) on clutter-v1: 160² views of the whole image, the
# ResNet-18 trunk cut at stride 4 (a 40×40 anchor grid), 3 size anchors from the training
# grasps, 6 angle classes (docs/rem.md).
model:
  name: rem
  options: {backbone: resnet18, stride: 4, orientations: 6, anchor_sizes: auto, anchors: 3,
            ensemble: true}
data:
  format: clutter
  size: 160
  inputs: rgbd
  mask_mode: none
  rotation_deg: 180.0
train:
  phases:
    - {epochs: 10, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.002, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: accuracy
