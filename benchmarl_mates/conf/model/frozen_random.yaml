# Frozen random backbone (ablation): MATES with the solo network randomly initialised
# (seeded by the experiment, as BenchMARL seeds every model) and frozen; no solo phase.
defaults:
  - layers/mates@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/frozen_random
  - override /experiment@_global_.experiment: mates

random_backbone: true
