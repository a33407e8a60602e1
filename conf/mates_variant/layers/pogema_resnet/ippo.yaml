# @package _global_
# Classic MARL with the POGEMA backbone: BenchMARL's IPPO, the encoder shared by actor
# and critic and trained with one optimizer on the summed loss (MatesIppoConfig).
defaults:
  - /algorithm/mates_ippo_config@algorithm
  - _self_
