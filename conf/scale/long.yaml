# @package _global_
# Long scale: the mini scale at 10x its multi-agent frames (600k), for the cells the mini
# budget left open (reproduce/RESULTS.md). 60 environments per worker in the multi-agent
# phase (measured on Discovery IPPO, 5 pairs: collection 4.2x and an iteration 1.7x faster
# than BenchMARL's 10, learning within seed spread), evaluated every 60k frames. The solo
# phase is the mini scale's own run (240k frames, 10 environments per worker, evaluated
# every 12k), so each cell starts from the same solo policies as its mini runs.
# ISAC cells add scale_for/long/isac.yaml, POGEMA scale_for_task/long/pogema/lifelong.yaml.
defaults:
  - mini
  - _self_

experiment:
  max_n_frames: 600_000
  evaluation_interval: 60_000
  on_policy_n_envs_per_worker: 60
  off_policy_n_envs_per_worker: 60
solo:
  experiment:
    evaluation_interval: 12_000
    on_policy_n_envs_per_worker: 10
    off_policy_n_envs_per_worker: 10
reproduce:
  scale: long
