# GR-ConvNet on Cornell as its paper trains it (sized for a GPU): 224 px RGB-D, Adam-like
# optimiser at lr 1e-3, batch 8, random rotation and zoom. Give the split with
# data.split_file=FILE (from `semgrasp split`) and data.fold=K.
# The window is a 300 px square about the image centre (Cornell objects sit near it), scaled to
# 224: never centred on the labels (data.legacy_gt_crop=true restores that, marked in records).
model:
  name: grconvnet
  options: {channel_size: 32, dropout: 0.1}
data:
  format: cornell
  size: 224
  crop_size: 300
  inputs: rgbd
  mask_mode: none
  rotation_deg: 180.0
  zoom: [1.0, 2.0]
  translate: 0.05
train:
  phases:
    - {epochs: 50, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.001, weight_decay: 0.0}
  schedule: {name: cosine, min_lr: 0.00001}
  amp: true
  monitor: accuracy
