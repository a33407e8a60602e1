# BenchMARL's default experiment for the actor model=layers/cnn.
defaults:
  - /experiment/base_experiment@_here_
