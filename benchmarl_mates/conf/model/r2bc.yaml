# R2BC (expert-guided baseline): a freshly initialised actor of the Classic MARL
# architecture, trained by behaviour cloning on the round-robin expert's labels.
defaults:
  - layers/finetune@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/r2bc
  - override /experiment@_global_.experiment: mates

random_backbone: true
