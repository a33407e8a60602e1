# Random policy: a frozen randomly initialised critic of the task's solo architecture;
# it never acts and nothing trains.
defaults:
  - /model/layers/frozen_backbone@_here_
  - _self_

random_backbone: true
