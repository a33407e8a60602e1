# @package _global_
# This model with algorithm=isac: BenchMARL's ISAC with the solo Q-networks written into
# SACLoss' Q-slots (MatesIsacConfig), and the solo phase (plain ISAC).
defaults:
  - /algorithm/mates_isac_config@algorithm
  - /solo: default
  - _self_

solo:
  algorithm: isac
# The critic module is built from the solo Q-network 0; MatesIsac fills every slot.
critic_model:
  q_slot: 0
