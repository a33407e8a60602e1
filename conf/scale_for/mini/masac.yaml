# @package _global_
# MASAC at the mini scale: ISAC's settings (scale_for/mini/isac.yaml). Its solo phase is
# ISAC's run with one agent, so it is the ISAC cells' cache entry.
defaults:
  - /scale_for/mini/isac
  - _self_
