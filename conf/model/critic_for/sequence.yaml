# BenchMARL's default critic for the actor model=sequence.
defaults:
  - /model/layers/mlp@_here_
