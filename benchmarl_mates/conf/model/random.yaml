# Random policy (ablation): uniform random actions; nothing trains.
defaults:
  - layers/random_policy@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/random
  - override /experiment@_global_.experiment: mates
