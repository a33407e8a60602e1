# BenchMARL's default critic for the actor model=layers/lstm.
defaults:
  - /model/layers/mlp@_here_
