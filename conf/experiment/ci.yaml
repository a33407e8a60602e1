# CI-sized MATES experiment: both phases (solo + multi-agent) in well under two minutes
# on 2 CPU cores. Not for results.
defaults:
  - /experiment/mates@_here_
  - _self_

max_n_frames: 1_200
on_policy_collected_frames_per_batch: 600
on_policy_n_envs_per_worker: 6
on_policy_n_minibatch_iters: 2
on_policy_minibatch_size: 200
off_policy_collected_frames_per_batch: 600
off_policy_n_envs_per_worker: 6
off_policy_n_optimizer_steps: 4
off_policy_train_batch_size: 64
off_policy_memory_size: 10_000
evaluation_interval: 600
evaluation_episodes: 2
create_json: False
