# Full fine-tuning: the solo actor, all of it trained from the solo weights.
defaults:
  - layers/finetune@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/finetune
  - override /experiment@_global_.experiment: mates
