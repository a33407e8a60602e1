# @package _global_
# QMIX at the mini scale: scale_for/mini/iddpg.yaml.
defaults:
  - /scale_for/mini/iddpg
  - _self_
