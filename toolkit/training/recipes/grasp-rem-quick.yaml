# REM (the third seed's rotation-ensemble grasp detector) in minutes on a laptop CPU, on
# `semgrasp synth --preset demo` data: 96 px RGB-D views, a ResNet-18 trunk cut at stride 4
# (a 24×24 grid: the demo's grasps are 3–18 px long in the view), 3 size anchors from the
# training grasps, 6 angle classes. `model.options.ensemble=false` gives the seed's ablation.
model:
  name: rem
  options: {backbone: resnet18, stride: 4, orientations: 6, anchor_sizes: auto, anchors: 3,
            ensemble: true}
data:
  format: clutter
  size: 96
  inputs: rgbd
  mask_mode: none
  rotation_deg: 180.0
train:
  phases:
    - {epochs: 30, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.002, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: accuracy
