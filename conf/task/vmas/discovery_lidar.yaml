# VMAS Discovery as in the paper: agent lidar on, 31 features per agent
# (position 2, velocity 2, target lidar 15, agent lidar 12).
defaults:
  - vmas_discovery_lidar_config
  - _self_

max_steps: 100
# Team size during training (the paper trains with 8)
n_agents: 8
n_targets: 7
lidar_range: 0.35
covering_range: 0.25
# Agents needed on a target to cover it. 1, for the team as for the solo counterpart:
# with BenchMARL's 2 one agent can never cover a target, so the counterpart would be
# unsolvable and the solo competence would not be the team's task.
agents_per_target: 1
targets_respawn: True
shared_reward: True
use_agent_lidar: True
n_lidar_rays_entities: 15
n_lidar_rays_agents: 12
