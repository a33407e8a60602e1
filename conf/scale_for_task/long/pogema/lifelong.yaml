# @package _global_
# The long scale of the POGEMA cell: the mini scale's deviation (4 agents on 12 x 12 maps,
# 1,500-frame batches with 4 passes, the same 30,000-frame solo phase;
# scale_for_task/mini/pogema/lifelong.yaml) at 4x its multi-agent frames, evaluated every
# 3,000. Measured: an iteration of Classic MARL takes 120-135 s here, 96% of it the
# ResNet's updates, and 60 environments per worker left it unchanged (123-135 s), so this
# cell keeps 10; at 7,500 frames Classic MARL was barely past the Random policy and
# MATES' adapter had not moved from the solo policy.
defaults:
  - /scale_for_task/mini/pogema/lifelong
  - _self_

experiment:
  max_n_frames: 30_000
  evaluation_interval: 3_000
  on_policy_n_envs_per_worker: 10
reproduce:
  checkpoint_frames: 6_000
