# BenchMARL's default critic for the actor model=layers/cnn.
defaults:
  - /model/layers/mlp@_here_
