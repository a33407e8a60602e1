# BenchMARL's default critic for the actor model=layers/gru.
defaults:
  - /model/layers/mlp@_here_
