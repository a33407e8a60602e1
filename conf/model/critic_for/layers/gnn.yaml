# BenchMARL's default critic for the actor model=layers/gnn.
defaults:
  - /model/layers/mlp@_here_
