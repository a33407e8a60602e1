reproduce:
  figure: fig3
  out: /work/results
  scale: long
  threads: 1
  checkpoint_frames: 6000
  episodes: 30
  team_sizes:
  - 2
  - 4
  - 8
  - 12
  - 16
experiment:
  sampling_device: cpu
  train_device: cpu
  buffer_device: cpu
  share_policy_params: true
  prefer_continuous_actions: true
  collect_with_grad: false
  parallel_collection: false
  gamma: 0.99
  lr: 0.0005
  adam_eps: 1.0e-06
  adam_extra_kwargs: {}
  clip_grad_norm: true
  clip_grad_val: 5.0
  soft_target_update: true
  polyak_tau: 0.005
  hard_target_update_frequency: 5
  exploration_eps_init: 0.8
  exploration_eps_end: 0.01
  exploration_anneal_frames: null
  max_n_iters: null
  max_n_frames: 30000
  on_policy_collected_frames_per_batch: 1500
  on_policy_n_envs_per_worker: 10
  on_policy_n_minibatch_iters: 4
  on_policy_minibatch_size: 400
  off_policy_collected_frames_per_batch: 6000
  off_policy_n_envs_per_worker: 60
  off_policy_n_optimizer_steps: 1000
  off_policy_train_batch_size: 128
  off_policy_memory_size: 1000000
  off_policy_init_random_frames: 0
  off_policy_use_prioritized_replay_buffer: false
  off_policy_prb_alpha: 0.6
  off_policy_prb_beta: 0.4
  evaluation: true
  render: false
  evaluation_interval: 3000
  evaluation_episodes: 30
  evaluation_deterministic_actions: true
  evaluation_static: false
  loggers:
  - csv
  project_name: benchmarl
  wandb_extra_kwargs: {}
  create_json: true
  save_folder: null
  restore_file: null
  restore_map_location: null
  checkpoint_interval: 0
  checkpoint_at_end: true
  keep_checkpoints_num: 3
  exclude_buffer_from_checkpoint: false
algorithm:
  share_param_critic: true
  clip_epsilon: 0.2
  entropy_coef: 0.0
  critic_coef: 1.0e-06
  loss_critic_type: l2
  lmbda: 0.9
  scale_mapping: biased_softplus_1.0
  use_tanh_normal: true
  minibatch_advantage: false
  solo: ${solo}
task:
  num_agents: 4
  size: 12
  density: 0.3
  map_name: null
  num_maps: 4
  obs_radius: 5
  episode_length: 64
  collision_system: soft
  reward: path
  path_reward: 0.1
  seed: 0
critic_model:
  name: mates
  backbone: null
  checkpoint: null
  train_head: false
  adapter_init: ${model.adapter_init}
  adapter_input_norm: ${model.adapter_input_norm}
  adapter_num_cells:
  - 64
  adapter_activation_class: torch.nn.Tanh
  adapter_channels: 32
  random_backbone: false
  q_slot: null
  lr: ${model.lr}
  solo_view: null
  check_finite: ${model.check_finite}
model:
  name: mates
  backbone: null
  checkpoint: null
  train_head: false
  adapter_init: identity
  adapter_input_norm: none
  adapter_num_cells:
  - 64
  adapter_activation_class: torch.nn.Tanh
  adapter_channels: 32
  random_backbone: false
  q_slot: null
  lr: null
  solo_view: null
  check_finite: false
solo:
  checkpoint: null
  experiment:
    max_n_frames: 30000
    evaluation_interval: 12000
    on_policy_n_envs_per_worker: 10
    off_policy_n_envs_per_worker: 10
  algorithm:
    critic_coef: 1.0
  cache_dir: null
  retrain: false
  select: last
seed: 1
