"""model=mates carries the critic, non-MATES runs compose exactly as BenchMARL alone."""
import shutil
from pathlib import Path

import benchmarl
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from benchmarl_mates.algorithms.variants import MatesIppoConfig
from benchmarl_mates.compose import compose_config

COMMAND = ["algorithm=ippo", "model=mates", "task=vmas/navigation"]


def _job(cfg):
    cfg = OmegaConf.to_container(cfg, resolve=False)
    cfg.pop("hydra", None)
    return cfg


@pytest.fixture(scope="module")
def benchmarl_alone(tmp_path_factory):
    """Composes with BenchMARL's own primary config: a copy of its conf folder, which the
    plugin does not recognise, so nothing of this package is on the search path."""
    conf = tmp_path_factory.mktemp("plain") / "conf_copy"
    shutil.copytree(Path(benchmarl.__file__).parent / "conf", conf)

    def _compose(overrides):
        with initialize_config_dir(version_base=None, config_dir=str(conf)):
            return compose(config_name="config", overrides=overrides)

    return _compose


def test_exact_command_adapts_the_critic():
    cfg = compose_config(COMMAND)
    assert cfg.model.name == "mates" and cfg.model.train_head is False
    assert cfg.critic_model.name == "mates", "critic stayed a plain MLP"
    assert cfg.critic_model.train_head is True
    assert cfg.critic_model.backbone is None  # the task's solo network, filled in when built
    assert OmegaConf.get_type(cfg.algorithm) is MatesIppoConfig
    assert cfg.experiment.loggers == ["csv"] and cfg.experiment.render is False


def test_mates_nh_freezes_the_value_head():
    cfg = compose_config(["algorithm=ippo", "model=mates_nh", "task=vmas/navigation"])
    assert cfg.critic_model.name == "mates" and cfg.critic_model.train_head is False


def test_explicit_critic_and_experiment_win():
    cfg = compose_config(COMMAND + ["model@critic_model=layers/mlp", "experiment=base_experiment"])
    assert cfg.critic_model.name == "mlp"
    assert cfg.experiment.loggers == ["csv", "wandb"]


def test_value_head_switch_from_the_command_line():
    cfg = compose_config(COMMAND + ["critic_model.train_head=false"])
    assert cfg.critic_model.train_head is False


@pytest.mark.parametrize(
    "overrides",
    [
        ["algorithm=mappo", "task=vmas/balance"],
        ["algorithm=ippo", "task=vmas/navigation"],
        ["algorithm=isac", "task=vmas/navigation", "model=layers/gru"],
        ["algorithm=mappo", "task=vmas/balance", "model=layers/deepsets", "seed=3"],
    ],
)
def test_non_mates_runs_compose_as_benchmarl_alone(overrides, benchmarl_alone):
    ours = compose_config(overrides)
    assert _job(ours) == _job(benchmarl_alone(overrides))
    assert OmegaConf.get_type(ours.algorithm) is OmegaConf.get_type(
        benchmarl_alone(overrides).algorithm
    )


@pytest.mark.parametrize("model", ["mates", "layers/mlp"])
def test_the_mini_scale_of_an_isac_cell_is_its_own(model):
    def config(algorithm):
        return compose_config(["scale=mini", f"algorithm={algorithm}", "task=vmas/navigation", f"model={model}"],
                              config_name="reproduce")

    isac, ippo = config("isac"), config("ippo")
    assert isac.algorithm.alpha_init == 0.01 and isac.experiment.off_policy_n_optimizer_steps == 200
    assert "alpha_init" not in ippo.algorithm
    assert isac.solo.select == "best" and ippo.solo.get("select", "last") == "last"
    # the rest of the mini scale is shared
    assert isac.experiment.lr == ippo.experiment.lr == 5e-4
    assert isac.solo.experiment.max_n_frames == ippo.solo.experiment.max_n_frames == 240_000
    assert isac.experiment.max_n_frames == 60_000


@pytest.mark.parametrize("model", ["mates", "layers/pogema_resnet"])
def test_the_mini_scale_of_the_pogema_cell_is_its_own(model):
    def config(task, *more):
        return compose_config(["scale=mini", "algorithm=ippo", f"task={task}", f"model={model}", *more],
                              config_name="reproduce")

    pogema, navigation = config("pogema/lifelong"), config("vmas/navigation")
    # what 2 cores can train: 4 agents on 12 x 12 maps, small batches, evaluated at 2-16 agents
    assert (pogema.task.num_agents, pogema.task.size, pogema.task.episode_length) == (4, 12, 64)
    assert pogema.experiment.max_n_frames == 7_500 and pogema.experiment.on_policy_collected_frames_per_batch == 1_500
    assert pogema.solo.experiment.max_n_frames == 30_000 and list(pogema.reproduce.team_sizes) == [2, 4, 8, 12, 16]
    # the VMAS cells keep the mini scale, and a command-line override still wins
    assert navigation.experiment.max_n_frames == 60_000 and navigation.reproduce.team_sizes is None
    assert config("pogema/lifelong", "task.num_agents=64").task.num_agents == 64


@pytest.mark.parametrize("task", ["vmas/navigation", "vmas/discovery_lidar"])
def test_the_long_scale_is_the_mini_scale_at_ten_times_the_frames_from_the_same_solo_runs(task):
    def config(scale, algorithm="ippo", run_task=task):
        return compose_config([f"scale={scale}", f"algorithm={algorithm}", f"task={run_task}", "model=mates"],
                              config_name="reproduce")

    long, mini = config("long"), config("mini")
    assert long.experiment.max_n_frames == 600_000 and long.experiment.evaluation_interval == 60_000
    assert long.experiment.on_policy_n_envs_per_worker == long.experiment.off_policy_n_envs_per_worker == 60
    assert long.experiment.lr == mini.experiment.lr and long.reproduce.scale == "long"
    # the solo phase is the mini scale's run: its settings as mini composes them
    assert long.solo.experiment.max_n_frames == 240_000
    assert long.solo.experiment.on_policy_n_envs_per_worker == mini.experiment.on_policy_n_envs_per_worker == 10
    assert long.solo.experiment.evaluation_interval == mini.experiment.evaluation_interval
    isac = config("long", "isac")
    assert isac.algorithm.alpha_init == 0.01 and isac.solo.select == "best"
    assert isac.experiment.off_policy_n_optimizer_steps == 200 and isac.experiment.max_n_frames == 600_000
    pogema = config("long", run_task="pogema/lifelong")
    assert (pogema.task.num_agents, pogema.task.size) == (4, 12)
    assert pogema.experiment.max_n_frames == 30_000 and pogema.experiment.on_policy_n_envs_per_worker == 10
    assert pogema.solo.experiment.max_n_frames == 30_000 and pogema.reproduce.checkpoint_frames == 6_000


@pytest.mark.slow  # its own solo phase (BenchMARL's default experiment settings, cut to 1,200 frames): 20 s
def test_the_readmes_python_api_builds_a_mates_experiment_with_benchmarls_own_experiment(tmp_path):
    # README, "Python API": the configs straight into BenchMARL's Experiment, the solo phase run as it is built
    import dataclasses

    from benchmarl.algorithms import IppoConfig
    from benchmarl.environments import VmasTask
    from benchmarl.experiment import Experiment, ExperimentConfig

    from benchmarl_mates.accounting import experiment_parameter_counts
    from benchmarl_mates.models.mates_mlp import MatesMlpConfig

    config = ExperimentConfig.get_from_yaml()
    config.max_n_frames, config.on_policy_collected_frames_per_batch, config.loggers = 1200, 600, []
    config.save_folder = str(tmp_path)
    experiment = Experiment(
        task=VmasTask.NAVIGATION.get_from_yaml(),
        algorithm_config=MatesIppoConfig(**vars(IppoConfig.get_from_yaml())),
        model_config=MatesMlpConfig.get_from_yaml(),
        critic_model_config=dataclasses.replace(MatesMlpConfig.get_from_yaml(), train_head=True),
        seed=0, config=config,
    )
    assert Path(experiment.algorithm.prerequisites["solo"]).is_file()
    assert experiment_parameter_counts(experiment)["agents"].trainable == 5_029  # as model=mates
