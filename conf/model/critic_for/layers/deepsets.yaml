# BenchMARL's default critic for the actor model=layers/deepsets.
defaults:
  - /model/layers/mlp@_here_
