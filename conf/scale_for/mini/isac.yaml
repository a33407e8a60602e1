# @package _global_
# Mini scale of the ISAC cells. SAC's temperature starts at 0.01, not BenchMARL's 1.0:
# Navigation's per-step rewards are about 0.01-0.02, so at alpha 1 the entropy term rules
# the Q-targets, and alpha, learned at lr 5e-4 over 200 updates per batch, falls too slowly
# to matter within 240k frames. Measured (python benchmarks/isac_budget.py, solo ISAC, one
# agent, 240k frames, seed 0): alpha_init 1.0 -> 0% of episodes completed at the end,
# 0.1 -> 3%, 0.01 -> 100% in 37 steps; Classic ISAC with 8 agents at 0.01 reached 57% at
# 480k frames, unsteadily (README, "ISAC at mini scale"). 200 updates of 128 frames per 6,000-frame batch
# (BenchMARL: 1,000) keep an ISAC run near the IPPO runs' wall time here.
# The solo phase keeps the checkpoint of its best evaluation (by mean return on the
# one-agent task), not its last: at this budget solo ISAC learns and then loses it (seed 0:
# 97-100% completed from 84k to 216k frames, 30% at its last evaluation, 240k; seed 1:
# 100% at the end; fixed alpha 0.01 also dipped to 77%; README, "ISAC at mini scale").
solo:
  select: best
experiment:
  off_policy_n_optimizer_steps: 200
algorithm:
  alpha_init: 0.01
