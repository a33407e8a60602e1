# @package _global_
# The other off-policy algorithms at the mini scale (IDDPG, MADDPG, IQL, VDN, QMIX): as the
# ISAC cells, 200 updates of 128 frames per 6,000-frame batch (BenchMARL: 1,000) and the
# solo phase's best checkpoint (by mean return on the one-agent task).
solo:
  select: best
experiment:
  off_policy_n_optimizer_steps: 200
