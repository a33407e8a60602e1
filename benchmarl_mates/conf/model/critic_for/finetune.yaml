# Full fine-tuning: the solo critic (ISAC: each Q-network from its solo slot), all trained.
defaults:
  - /model/layers/finetune@_here_
  - _self_

lr: ${model.lr}
