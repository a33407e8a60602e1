# Primary config of `python -m benchmarl_mates.reproduce.job` (reproduce/fig*.sh): a
# benchmarl.run job (this package's config.yaml) at one of the scales in scale/, plus what
# the figure adds. Run folders are named by the run's overrides, so a re-run finds its
# finished runs and skips them, and fig3 evaluates the runs fig2 trained.
defaults:
  - _self_  # first: the methods' typed run schema refuses keys merged after it
  - config
  - scale: ci
  # what a scale sets for one algorithm only (scale_for/<scale>/<algorithm>.yaml, if any)
  - optional scale_for: ${scale}/${algorithm}
  # what a scale sets for one task only (scale_for_task/<scale>/<task>.yaml, if any)
  - optional scale_for_task: ${scale}/${task}
  # the sweeps vary the algorithm and the task (Hydra composes a sweep once without its
  # swept values, and the method hooks need an algorithm, task.n_agents=8 a task): IPPO,
  # the paper's main algorithm, and Navigation when none is given
  - override algorithm: ippo
  - override task: vmas/navigation

reproduce:
  # fig2: train, logging the task metric at every evaluation; fig3, fig4: also evaluate
  # the final policy at each team size (benchmarl_mates.evaluate)
  figure: fig2
  # runs go to <out>/runs/<scale>/<overrides>/ (relative: to where the sweep is launched)
  out: reproduce/results
  # set by the scale config
  scale: ???
  # torch and OpenMP threads of each job: the cores it has. On 2 cores with 2 parallel jobs,
  # 1 (a run sharing 2 cores with three others took 122-136 s per iteration at default
  # threads, 14-20 s at one thread)
  threads: 1
  # a checkpoint every N frames of the run (rounded up to whole batches; 0: none before
  # the end); a rerun of a killed job resumes from the newest, so at most N frames are
  # lost. Only the newest is kept (ISAC's hold the replay buffer)
  checkpoint_frames: 60_000
  # held-out episodes per team size; team sizes (null: the task's, as in Fig. 3 and 4)
  episodes: 30
  team_sizes: null

hydra:
  run:
    dir: ${reproduce.out}/runs/${reproduce.scale}/${hydra:job.override_dirname}
  sweep:
    dir: ${reproduce.out}/runs/${reproduce.scale}
    subdir: ${hydra:job.override_dirname}
  job:
    config:
      override_dirname:
        kv_sep: "="
        item_sep: ","
        exclude_keys:
          - reproduce.figure
          - reproduce.out
          - reproduce.threads
          - reproduce.checkpoint_frames
          - reproduce.episodes
          - reproduce.team_sizes
          - scale
