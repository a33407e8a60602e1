# Solo with the real N_i: the frozen solo actor on every agent, nothing trained, the
# neighbour features passed through the solo network's never-trained weights for them.
defaults:
  - layers/frozen_backbone@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/solo_visible
  - override /experiment@_global_.experiment: mates
