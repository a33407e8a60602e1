# @package _global_
# CI size: every step of a figure in minutes on 2 cores. Not for results.
defaults:
  - override /experiment: ci

experiment:
  create_json: true
reproduce:
  scale: ci
  episodes: 2
  team_sizes: [2, 4]
  checkpoint_frames: 600  # every batch: the resume path runs in the tests
