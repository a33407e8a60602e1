# BenchMARL's default experiment for the actor model=layers/mlp.
defaults:
  - /experiment/base_experiment@_here_
