# Solo with the real N_i: the frozen solo critic.
defaults:
  - /model/layers/frozen_backbone@_here_
  - _self_
