# MATES-NH: MATES' actor; critic: critic_for/mates_nh (value head frozen).
defaults:
  - layers/mates@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/mates_nh
  - override /experiment@_global_.experiment: mates
