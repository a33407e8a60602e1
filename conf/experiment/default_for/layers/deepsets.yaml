# BenchMARL's default experiment for the actor model=layers/deepsets.
defaults:
  - /experiment/base_experiment@_here_
