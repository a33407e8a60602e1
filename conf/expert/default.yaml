# R2BC's expert (model=r2bc): the Classic MARL policy of this task and algorithm, frozen.
# A BenchMARL checkpoint of a Classic MARL run on this task with this algorithm;
# null: train it once (a prerequisite run), then reuse it from the cache.
checkpoint: null
# Overrides of the experiment config for the expert's training only (e.g. frames)
experiment: {}
# Overrides of the algorithm config for the expert's training only (e.g. +expert.algorithm.entropy_coef=0.0
# with algorithm.entropy_coef=0.01: an entropy bonus in the multi-agent run only)
algorithm: {}
# Where expert runs are cached; null: $BENCHMARL_MATES_CACHE, else ~/.cache/benchmarl_mates
cache_dir: null
# Train the expert again even if it is cached
retrain: false
# Which checkpoint the expert keeps: last (BenchMARL's checkpoint at end), best (the one of
# its best evaluation, by mean episode return; for runs that learn and then lose it) or
# best_headline (likewise, by the task's headline metric: Navigation's steps to complete)
select: last
