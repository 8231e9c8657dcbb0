# Minutes on a laptop CPU on `semgrasp synth --preset demo` data: for the demo, CI and the
# docs' comparison table, not for published scores.
model:
  name: grconvnet
  options: {channel_size: 8, dropout: 0.0}
data:
  format: clutter
  size: 96
  inputs: rgbd
  mask_mode: none
  rotation_deg: 180.0
train:
  phases:
    - {epochs: 30, batch_size: 8, freeze: []}
  optimizer: {name: adamw, lr: 0.005, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00002}
  amp: true
  monitor: accuracy
