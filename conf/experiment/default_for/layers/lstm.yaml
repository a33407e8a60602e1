# BenchMARL's default experiment for the actor model=layers/lstm.
defaults:
  - /experiment/base_experiment@_here_
