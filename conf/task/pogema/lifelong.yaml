# Lifelong multi-agent pathfinding on POGEMA (on_target="restart"): a new goal as soon as
# one is reached. Observation after Follower: 2 x 11 x 11 per agent.
defaults:
  - pogema_lifelong_config
  - _self_

# Team size during training (the paper trains with 64)
num_agents: 64
# Random maps: side length and obstacle density (ignored when map_name is set)
size: 32
density: 0.3
# A named pogema map instead of random ones (e.g. "wfi_warehouse"), or null
map_name: null
# Random maps are drawn once (seeds seed..seed+num_maps-1) and kept: static obstacles let
# every map keep its shortest-path maps; agents are placed anew at every reset
num_maps: 4
# Observation radius: windows of 2 r + 1 = 11 cells (the paper's 11 x 11)
obs_radius: 5
# Steps per episode
episode_length: 128
# pogema's collision system: soft, priority or block_both
collision_system: soft
# path: Follower's reward, path_reward for each step onto the next cell of the shortest
# path to the current goal. The backbone is Follower's, which learns to follow that path
# within a fraction of the frames the sparse goal reward needs; the paper's metric,
# throughput, does not depend on it. goal: pogema's native +1 per goal reached.
reward: path
path_reward: 0.1
# Seed of the maps and of agent placement (the experiment's seed replaces it for training)
seed: 0
