# Adapter-only (ablation): the adapter's architecture alone as the actor, from scratch.
defaults:
  - layers/adapter_only@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/adapter_only
  - override /experiment@_global_.experiment: mates
