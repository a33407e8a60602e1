# Solo baseline: the frozen solo critic, N_i shown as the single-agent counterpart shows it.
defaults:
  - /model/layers/frozen_backbone@_here_
  - _self_

mask_neighbours: true
