"""Tiny MATES experiments (CI preset, a few iterations) shared by the tests."""
import os

import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides


#: under pytest-xdist (``-n``): this worker's name; the workers split the cores between them
WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if WORKER is not None:
    threads = max(1, len(os.sched_getaffinity(0)) // int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")))
    torch.set_num_threads(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)  # the subprocesses' too


@pytest.fixture(scope="session", autouse=True)
def solo_cache(tmp_path_factory):
    """Every solo phase of the test session trains into (and is reused from) one tmp cache,
    shared by the xdist workers (the cache's own locking makes a worker wait for a solo
    phase another is training, then reuse it)."""
    if WORKER is None:
        cache = tmp_path_factory.mktemp("solo_cache")
    else:
        cache = tmp_path_factory.getbasetemp().parent / "solo_cache"
        cache.mkdir(exist_ok=True)
    previous = os.environ.get("BENCHMARL_MATES_CACHE")
    os.environ["BENCHMARL_MATES_CACHE"] = str(cache)
    yield cache
    if previous is None:
        del os.environ["BENCHMARL_MATES_CACHE"]
    else:
        os.environ["BENCHMARL_MATES_CACHE"] = previous


def ci_overrides(tmp_path, model="mates", task="vmas/navigation", *extra):
    return [
        "algorithm=ippo",
        f"model={model}",
        f"task={task}",
        "experiment=ci",
        f"experiment.save_folder={tmp_path}",
        *extra,
    ]


@pytest.fixture
def build(tmp_path):
    """``build(model, task, *overrides)`` -> the Experiment ``benchmarl.run`` would run."""

    def _build(model="mates", task="vmas/navigation", *extra):
        return experiment_from_overrides(ci_overrides(tmp_path, model, task, *extra))

    return _build


def solo_tensors(checkpoint, network):
    """``{name inside the solo network: tensor}`` of the solo checkpoint."""
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)["loss_agents"]
    prefix = f"{network}_network_params."  # actor, critic or qvalue
    return {
        k[len(prefix):]: v
        for k, v in state.items()
        if k.startswith(prefix) and not k[len(prefix):].startswith("__")
    }


def roles(loss):
    """``{loss parameter name: role}`` as the models declare them."""
    from benchmarl_mates.models.roles import loss_roles

    return loss_roles(loss)


def assert_roles_applied(loss, benchmarl_own=False):
    """Every loss parameter (but SAC's temperature; with ``benchmarl_own``, BenchMARL's own
    critic or mixer too) has a declared role, and is trainable exactly when that role is not
    frozen; returns the roles."""
    from benchmarl_mates.models.roles import FROZEN

    declared = roles(loss)
    for name, param in loss.named_parameters():
        if name.rsplit(".", 1)[-1] == "log_alpha" or (benchmarl_own and name not in declared):
            continue
        assert name in declared, f"{name} has no role"
        assert param.requires_grad == (declared[name] != FROZEN), f"{name}: {declared[name]}, requires_grad={param.requires_grad}"
    return declared


def solo_run(tmp_path, task="vmas/navigation", algorithm="ippo", cache=None, select="last", **task_changes):
    """The solo phase of ``algorithm=<algorithm> model=mates task=<task> experiment=ci``
    keeping its ``select`` checkpoint, with ``task_changes`` made to the multi-agent task
    first (e.g. another lidar)."""
    import dataclasses

    from benchmarl.hydra_config import (
        load_algorithm_config_from_hydra,
        load_experiment_config_from_hydra,
    )
    from omegaconf import OmegaConf

    from benchmarl_mates.compose import compose_config
    from benchmarl_mates.prerequisites.settings import RunSettings
    from benchmarl_mates.prerequisites.solo import solo_phase
    from benchmarl_mates.tasks.registry import profile_of

    cfg = compose_config([f"algorithm={algorithm}", "model=mates", f"task={task}", "experiment=ci"])
    network = profile_of(task).solo_network()
    algorithm_config = load_algorithm_config_from_hydra(cfg.algorithm)
    return solo_phase(
        task_name=task,
        task_config={**OmegaConf.to_container(cfg.task, resolve=True), **task_changes},
        algorithm_config=dataclasses.replace(algorithm_config, solo={}),
        actor=network,
        critic=network,
        experiment_config=load_experiment_config_from_hydra(cfg.experiment),
        seed=0,
        settings=RunSettings(cache_dir=None if cache is None else str(cache), select=select),
    )


def assert_built_without_running_anything(experiment, monkeypatch):
    """The experiment's algorithm class, built again from its config, trains, rolls out and
    loads nothing (every prerequisite entry point made to fail shows it: the prerequisite
    step ran in the config's get_algorithm, before it), and one built without the step says so."""
    from benchmarl_mates.prerequisites import demonstrations, run, step

    def refused(*args, **kwargs):
        raise AssertionError("the constructor ran a prerequisite")

    with monkeypatch.context() as patch:
        for module, name in ((step, "solo_phase"), (step, "configured_run"), (step, "resolve_checkpoint"),
                             (run.PrerequisiteRun, "checkpoint"), (demonstrations.Demonstrations, "load")):
            patch.setattr(module, name, refused)
        config, cls = experiment.algorithm_config, type(experiment.algorithm)
        assert cls(**config.__dict__, experiment=experiment).prerequisites == experiment.prerequisites
        prerequisites = experiment.prerequisites
        del experiment.prerequisites
        with pytest.raises(RuntimeError, match="built by its config's get_algorithm, which runs the prerequisite step"):
            cls(**config.__dict__, experiment=experiment)
        experiment.prerequisites = prerequisites
