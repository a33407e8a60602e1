# @package _global_
# The other off-policy algorithms at the mini scale (IDDPG, MADDPG, IQL, VDN, QMIX): as the
# ISAC cells, 200 updates of 128 frames per 6,000-frame batch (BenchMARL: 1,000), and the
# solo phase's checkpoint of fewest steps to complete the one-agent task (best_headline),
# not of best return: solo IDDPG (seed 0) completed 100% of its evaluations in 25-34 steps
# at 84k-168k frames, and the best return was at 192k, 70% in 56 steps; solo IQL's completion
# swung between 30% and 100% from one evaluation to the next, and its best return was 50%.
solo:
  select: best_headline
experiment:
  off_policy_n_optimizer_steps: 200
