# The default experiment of MATES runs: BenchMARL's base_experiment, made runnable on a
# machine without a wandb account, display or network.
defaults:
  - /experiment/base_experiment@_here_
  - _self_

# BenchMARL's [csv, wandb] stops with "wandb could not be imported" on a plain install
loggers: [csv]
# BenchMARL's csv video logging needs torchvision.io.write_video (gone in torchvision 0.26):
# videos through wandb offline (README, Videos); off here, as every cached solo run was keyed
render: False
# Save the final weights, so that the run can be evaluated or reloaded
checkpoint_at_end: True
