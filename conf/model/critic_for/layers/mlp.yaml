# BenchMARL's default critic for the actor model=layers/mlp.
defaults:
  - /model/layers/mlp@_here_
