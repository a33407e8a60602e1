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
    - algorithm=isac
    - task=vmas/discovery_lidar
    - task.n_agents=8
    - reproduce.team_sizes=[1,2,4,8,12,16]
    - solo.select=best_headline
    - solo.experiment.max_n_frames=1920000
    - model=finetune
    - seed=1
    - reproduce.out=/work/lane/out
    - reproduce.threads=1
  job:
    name: job
    chdir: null
    override_dirname: algorithm=isac,model=finetune,seed=1,solo.experiment.max_n_frames=1920000,solo.select=best_headline,task.n_agents=8,task=vmas/discovery_lidar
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
    cwd: /work/lane
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/lane/venv/lib/python3.11/site-packages/benchmarl_mates/conf
      schema: file
      provider: benchmarl-mates
    - path: benchmarl.conf
      schema: pkg
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: /work/lane/out/runs/long/algorithm=isac,model=finetune,seed=1,solo.experiment.max_n_frames=1920000,solo.select=best_headline,task.n_agents=8,task=vmas/discovery_lidar
    choices:
      scale: long
      model: finetune
      task: vmas/discovery_lidar
      algorithm: isac
      experiment: mates
      mates_variant: finetune/isac
      solo: default
      model@critic_model: critic_for/finetune/isac
      scale_for_task: long/vmas/discovery_lidar
      scale_for: long/isac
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
