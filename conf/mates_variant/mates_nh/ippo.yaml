# @package _global_
# This model with algorithm=ippo: BenchMARL's IPPO, frozen tensors kept out of its
# optimizers (MatesIppoConfig), and the solo phase (plain IPPO).
defaults:
  - /algorithm/mates_ippo_config@algorithm
  - /solo: default
  - _self_

solo:
  algorithm: ippo
