# @package _global_
# IQL at the mini scale: scale_for/mini/iddpg.yaml.
defaults:
  - /scale_for/mini/iddpg
  - _self_
