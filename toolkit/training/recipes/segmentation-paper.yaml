# The main paper's training (section IV-B): 200 epochs, the first 50 with the backbone frozen
# at batch 6, then 150 unfrozen at batch 8; SGD, momentum 0.9, initial lr 0.007, cosine decay.
# Weight decay, the crop size and the scale range are not given in the paper: these are the
# usual DeepLabV3+ values (docs/training.md). Sized for a GPU.
model:
  name: improved_deeplabv3plus
data:
  size: 512
  scale_range: [0.5, 2.0]
  hflip: true
train:
  phases:
    - {epochs: 50, batch_size: 6, freeze: [encoder]}
    - {epochs: 150, batch_size: 8, freeze: []}
  optimizer: {name: sgd, lr: 0.007, momentum: 0.9, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.00007}
  monitor: miou
