# @package _global_
# Paper scale. The paper gives no frame budgets; this is BenchMARL's default experiment
# (3M frames per run, its batch and update settings, lr 5e-5), with a solo phase of the
# same 3M frames and evaluation every 120k frames on 30 episodes. For a cluster
# (hydra/launcher=mates_slurm); the README states the compute it needs.
defaults:
  - override /experiment: mates

experiment:
  evaluation_interval: 120_000
  evaluation_episodes: 30
  create_json: true
solo:
  experiment:
    max_n_frames: 3_000_000
reproduce:
  scale: paper
  episodes: 30
