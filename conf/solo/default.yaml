# The solo phase: the plain algorithm on the task's single-agent counterpart.
# A BenchMARL checkpoint of the solo experiment (checkpoints/checkpoint_<frames>.pt);
# by default trained once, then reused from the cache.
checkpoint: ${mates_solo_checkpoint:}
# The algorithm of the solo phase (BenchMARL registry name; set by mates_variant)
algorithm: ???
# Where solo runs are cached (key: task, algorithm, models, seed, training settings);
# null: $BENCHMARL_MATES_CACHE, else ~/.cache/benchmarl_mates
cache_dir: null
# Overrides of the experiment config for the solo phase only (e.g. max_n_frames: 600_000)
experiment: {}
