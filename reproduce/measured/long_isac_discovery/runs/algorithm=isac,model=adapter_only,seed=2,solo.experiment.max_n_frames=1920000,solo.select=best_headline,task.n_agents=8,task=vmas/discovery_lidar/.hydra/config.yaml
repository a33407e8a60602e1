reproduce:
  figure: fig3
  out: /work/lane/out
  scale: long
  threads: 1
  checkpoint_frames: 60000
  episodes: 30
  team_sizes:
  - 1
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
  max_n_frames: 600000
  on_policy_collected_frames_per_batch: 6000
  on_policy_n_envs_per_worker: 60
  on_policy_n_minibatch_iters: 10
  on_policy_minibatch_size: 400
  off_policy_collected_frames_per_batch: 6000
  off_policy_n_envs_per_worker: 60
  off_policy_n_optimizer_steps: 200
  off_policy_train_batch_size: 128
  off_policy_memory_size: 1000000
  off_policy_init_random_frames: 0
  off_policy_use_prioritized_replay_buffer: false
  off_policy_prb_alpha: 0.6
  off_policy_prb_beta: 0.4
  evaluation: true
  render: false
  evaluation_interval: 60000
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
  num_qvalue_nets: 2
  loss_function: l2
  delay_qvalue: true
  target_entropy: auto
  discrete_target_entropy_weight: 0.2
  alpha_init: 0.01
  min_alpha: null
  max_alpha: null
  fixed_alpha: false
  scale_mapping: biased_softplus_1.0
  use_tanh_normal: true
  critic_warmup_frames: 0
  alpha_lr: null
  solo: ${solo}
task:
  max_steps: 100
  n_agents: 8
  n_targets: 7
  lidar_range: 0.35
  covering_range: 0.25
  agents_per_target: 1
  targets_respawn: true
  shared_reward: true
  use_agent_lidar: true
  n_lidar_rays_entities: 15
  n_lidar_rays_agents: 12
critic_model:
  name: adapter_only
  adapter_num_cells:
  - 64
  adapter_activation_class: torch.nn.Tanh
  adapter_channels: 32
  lr: ${model.lr}
model:
  name: adapter_only
  adapter_num_cells:
  - 64
  adapter_activation_class: torch.nn.Tanh
  adapter_channels: 32
  lr: null
solo:
  checkpoint: null
  experiment:
    max_n_frames: 1920000
    evaluation_interval: 12000
    on_policy_n_envs_per_worker: 10
    off_policy_n_envs_per_worker: 10
  algorithm: {}
  cache_dir: null
  retrain: false
  select: best_headline
  policy: null
  critic: null
seed: 2
