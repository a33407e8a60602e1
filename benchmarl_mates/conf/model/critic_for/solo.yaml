# Solo baseline: the frozen solo critic.
defaults:
  - /model/layers/frozen_backbone@_here_
  - _self_
