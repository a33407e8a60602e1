# BenchMARL's default experiment for the actor model=sequence.
defaults:
  - /experiment/base_experiment@_here_
