# BenchMARL's default experiment for the actor model=layers/gru.
defaults:
  - /experiment/base_experiment@_here_
