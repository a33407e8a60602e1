# MATES-NH actor: identical to MATES' (the variants differ in the critic's value head).
defaults:
  - /model/mates@_here_
  - _self_
