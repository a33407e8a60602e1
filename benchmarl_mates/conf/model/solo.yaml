# Solo baseline (the paper's): the frozen solo actor on every agent, no adapter, nothing
# trained, without access to neighbour information: N_i is shown as the single-agent
# counterpart shows it (model=solo_visible passes the real N_i).
defaults:
  - layers/frozen_backbone@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/solo
  - override /experiment@_global_.experiment: mates

mask_neighbours: true
