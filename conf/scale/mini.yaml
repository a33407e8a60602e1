# @package _global_
# Mini scale, for a 2-core machine: Navigation with IPPO, every method. Multi-agent phase
# 60k frames, solo phase 240k (the solo policy must be competent before it is
# transferred), lr 5e-4 for every method (BenchMARL's 5e-5 learns too little in 60k
# frames), 10 minibatch passes per 6,000-frame batch (BenchMARL's 45 would take 4.5x as
# long), 30 evaluation episodes. Measured: Fig. 2-4 with a team of 3, 3 seeds, 53 min;
# with the paper's team of 8, seed 0 (--seeds 0), 32 min. ISAC cells add
# scale_for/mini/isac.yaml.
defaults:
  - override /experiment: mates

experiment:
  max_n_frames: 60_000
  lr: 5e-4
  on_policy_n_minibatch_iters: 10
  evaluation_interval: 12_000
  evaluation_episodes: 30
  create_json: true
solo:
  experiment:
    max_n_frames: 240_000
reproduce:
  scale: mini
  episodes: 30
