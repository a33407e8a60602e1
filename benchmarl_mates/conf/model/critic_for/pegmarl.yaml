# PegMARL critic: the Classic MARL critic, from scratch.
defaults:
  - /model/layers/finetune@_here_
  - _self_

random_backbone: true
lr: ${model.lr}
