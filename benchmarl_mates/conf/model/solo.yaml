# Solo baseline: the frozen solo actor on every agent, no adapter, nothing trained.
defaults:
  - layers/frozen_backbone@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/solo
  - override /experiment@_global_.experiment: mates
