# @package _global_
# Mini scale of the POGEMA cell: a deviation from the paper's 64 agents on 32 x 32 maps,
# which this 2-core, 24 GiB machine cannot train. Measured: the mini scale's 6,000-frame
# batches with 64 agents (384,000 observations through the ResNet) and with 16 agents on
# 16 x 16 maps (96,000) were killed for memory in the first iteration; a 1,200-frame batch
# of 16 agents took 512 s on one thread (the ResNet's convolutions: about 18 MFLOP per
# observation forward). So: 4 agents on 12 x 12 maps (POGEMA's density 0.3), 64-step
# episodes, 1,500-frame batches (6,000 observations) with 4 passes, 7,500 multi-agent
# frames after a 30,000-frame solo phase, evaluated at 2-16 agents on the same maps.
task:
  num_agents: 4
  size: 12
  episode_length: 64
experiment:
  max_n_frames: 7_500
  on_policy_collected_frames_per_batch: 1_500
  on_policy_n_minibatch_iters: 4
  evaluation_interval: 1_500
solo:
  experiment:
    max_n_frames: 30_000
reproduce:
  team_sizes: [2, 4, 8, 12, 16]
