hydra:
  run:
    dir: ${reproduce.out}/runs/${reproduce.scale}/${hydra:job.override_dirname}
  sweep:
    dir: ${reproduce.out}/runs/${reproduce.scale}
    subdir: ${hydra:job.override_dirname}
  launcher:
    _target_: hydra._internal.core_plugins.basic_launcher.BasicLauncher
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: RUN
  searchpath: []
  callbacks:
    mates_task_check:
      _target_: benchmarl_mates.hydra_callbacks.TaskConfigCheck
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra.mode=RUN
    task:
    - scale=long
    - reproduce.figure=fig3
    - algorithm=ippo
    - task=pogema/lifelong
    - model=mates_nh
    - algorithm.critic_coef=1e-6
    - +solo.algorithm.critic_coef=1.0
    - seed=2
    - reproduce.out=/work/results
    - reproduce.threads=1
  job:
    name: job
    chdir: null
    override_dirname: +solo.algorithm.critic_coef=1.0,algorithm.critic_coef=1e-6,algorithm=ippo,model=mates_nh,seed=2,task=pogema/lifelong
    id: ???
    num: ???
    config_name: reproduce
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - reproduce.figure
        - reproduce.out
        - reproduce.threads
        - reproduce.checkpoint_frames
        - reproduce.episodes
        - reproduce.team_sizes
        - scale
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /tmp
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/sweep-venv/lib/python3.11/site-packages/benchmarl_mates/conf
      schema: file
      provider: benchmarl-mates
    - path: benchmarl.conf
      schema: pkg
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/results/runs/long/+solo.algorithm.critic_coef=1.0,algorithm.critic_coef=1e-6,algorithm=ippo,model=mates_nh,seed=2,task=pogema/lifelong
    choices:
      scale: long
      model: mates_nh
      task: pogema/lifelong
      algorithm: ippo
      experiment: mates
      mates_variant: mates_nh/ippo
      solo: default
      model@critic_model: critic_for/mates_nh/ippo
      scale_for_task: long/pogema/lifelong
      scale_for: long/ippo
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: basic
      hydra/output: default
  verbose: false
