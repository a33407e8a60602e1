# @package _global_
# model=mates with algorithm=ippo: BenchMARL's IPPO, frozen tensors kept out of its
# optimizers (MatesIppoConfig), and the solo phase.
defaults:
  - /algorithm/mates_ippo_config@algorithm
  - /solo@solo: default
  - _self_
