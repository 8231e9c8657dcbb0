# Fine-tuning a trained segmenter (--init CKPT, e.g. zoo:improved-deeplabv3plus) on a lab's own
# data: the quick recipe with the encoder frozen (its norm layers too) and a twentieth of the
# learning rate, so a few epochs on a few images adapt the decoder and head without undoing
# what the encoder learned. The input size follows the checkpoint (docs/training.md). Measured
# on the demo (docs/training.md, "A learning rate for fine-tuning"): 2 epochs on the demo's 48
# training images keep the zoo's clutter-v1 test MIoU (0.521 → 0.522), where the quick recipe's
# lr 0.002 lowers it to 0.380.
model:
  name: improved_deeplabv3plus
data:
  size: 160
  scale_range: [0.75, 1.25]
  hflip: true
train:
  phases:
    - {epochs: 10, batch_size: 8, freeze: [encoder]}
  optimizer: {name: adamw, lr: 0.0001, weight_decay: 0.0001}
  schedule: {name: cosine, min_lr: 0.000001}
  amp: true
  monitor: miou
