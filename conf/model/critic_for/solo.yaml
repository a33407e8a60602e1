# Solo baseline: the frozen solo critic.
defaults:
  - /model/solo@_here_
  - _self_
