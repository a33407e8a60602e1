# The solo phase: the plain algorithm on the task's single-agent counterpart, run by MATES'
# algorithms before the models are built (when a model loads solo weights).
# A BenchMARL checkpoint of the solo experiment (checkpoints/checkpoint_<frames>.pt);
# null: train the solo phase once, then reuse it from the cache.
checkpoint: null
# Overrides of the experiment config for the solo phase only (e.g. +solo.experiment.max_n_frames=600000)
experiment: {}
# Overrides of the algorithm config for the solo phase only (e.g. +solo.algorithm.entropy_coef=0.0
# with algorithm.entropy_coef=0.01: an entropy bonus in the multi-agent run only)
algorithm: {}
# Where solo runs are cached (key: task, algorithm, models, seed, training settings);
# null: $BENCHMARL_MATES_CACHE, else ~/.cache/benchmarl_mates
cache_dir: null
# Train the solo phase again even if the cache holds it
retrain: false
# Which checkpoint the solo phase keeps: last (BenchMARL's checkpoint at end), best (the one of
# its best evaluation, by mean episode return; for runs that learn and then lose it) or
# best_headline (likewise, by the task's headline metric: Navigation's steps to complete)
select: last
# A solo policy trained outside BenchMARL (no solo phase): a TorchScript file (torch.jit.save) or a
# factory package.module:function returning a torch.nn.Module (README: "A frozen policy from outside BenchMARL")
policy: null
# Its critic likewise (a state-value or Q-network); null: BenchMARL's MLP critic, trained from scratch
critic: null
