# PegMARL (expert-guided baseline): the Classic MARL networks (the task's solo network
# architecture, randomly initialised, all trained) with PegMARL's shaped rewards.
defaults:
  - layers/finetune@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/pegmarl
  - override /experiment@_global_.experiment: mates

random_backbone: true
