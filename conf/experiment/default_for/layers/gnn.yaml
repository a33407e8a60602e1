# BenchMARL's default experiment for the actor model=layers/gnn.
defaults:
  - /experiment/base_experiment@_here_
