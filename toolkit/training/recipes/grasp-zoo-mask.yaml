# The zoo's mask-guided GR-ConvNets (blank-trained: --mask-mode blank; mask channel:
# --mask-mode channel data.inputs=rgbd-mask): one item per object, the view a 72-pixel window
# centred on the target's mask (the segmented one at test time), magnified to 96², so the
# target is seen larger than in the whole image. Training fixes as in grasp-zoo.yaml.
model:
  name: grconvnet
  options: {channel_size: 8, dropout: 0.0}
data:
  format: clutter
  size: 96
  crop_size: 72
  centre_on_mask: true
  inputs: rgbd
  mask_mode: blank
  rotation_deg: 180.0
  translate: 0.05
  width_scale: 150.0
quality_positive_weight: 10.0
width_loss_pixels: grasp
train:
  phases:
    - {epochs: 5, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.005, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: accuracy
