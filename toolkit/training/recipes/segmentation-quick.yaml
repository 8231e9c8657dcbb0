# Minutes on a laptop CPU at a small size: for the demo, CI and smoke tests, not for scores.
model:
  name: improved_deeplabv3plus
data:
  size: 96
  scale_range: [0.75, 1.25]
  hflip: true
train:
  phases:
    - {epochs: 20, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.002, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: miou
