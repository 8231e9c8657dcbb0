# The zoo's SSDlite320-MobileNetV3 detector (SSD-GRCNN, YOLO–GG) on clutter-v1's 160×120 images.
model:
  name: ssdlite
  options: {size: 160, width_mult: 0.5, min_ratio: 0.1, bn_momentum: 0.1}
data:
  hflip: true
  vflip: true
train:
  phases:
    - {epochs: 24, batch_size: 4, freeze: []}
  optimizer: {name: adamw, lr: 0.002, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  grad_clip: 10.0
  monitor: map50
