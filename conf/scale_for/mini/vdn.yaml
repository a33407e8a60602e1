# @package _global_
# VDN at the mini scale: scale_for/mini/iddpg.yaml.
defaults:
  - /scale_for/mini/iddpg
  - _self_
