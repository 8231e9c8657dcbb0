# The zoo's GR-ConvNet (scripts/train-zoo.sh, docs/zoo.md) on clutter-v1's 160×120 images:
# the whole image at full resolution (160² view), and the three training fixes measured in
# docs/zoo.md: positive quality pixels weighted ×10 (no all-zero start), the width loss only
# on grasp pixels (widths not pulled towards 0), the width normalisation below.
model:
  name: grconvnet
  options: {channel_size: 8, dropout: 0.0}
data:
  format: clutter
  size: 160
  inputs: rgbd
  mask_mode: none
  rotation_deg: 180.0
  width_scale: 150.0
quality_positive_weight: 10.0
width_loss_pixels: grasp
train:
  phases:
    - {epochs: 20, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.005, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: accuracy
