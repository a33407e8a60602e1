# @package _global_
# The long scale of the ISAC cells: the mini scale's ISAC settings (SAC's temperature from
# 0.01, 200 updates per batch, the solo phase's best checkpoint; scale_for/mini/isac.yaml).
defaults:
  - /scale_for/mini/isac
  - _self_
