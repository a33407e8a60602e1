"""Tiny MATES experiments (CI preset, a few iterations) shared by the tests."""
import os
import sys
import textwrap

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
    step ran in the config's get_algorithm, before it), and one built without what the step
    prepared is refused."""
    from benchmarl_mates.prerequisites import demonstrations, run, step

    def refused(*args, **kwargs):
        raise AssertionError("the constructor ran a prerequisite")

    with monkeypatch.context() as patch:
        for module, name in ((step, "solo_phase"), (step, "configured_run"), (step, "resolve_checkpoint"),
                             (run.PrerequisiteRun, "checkpoint"), (demonstrations.Demonstrations, "load")):
            patch.setattr(module, name, refused)
        config, cls, prepared = experiment.algorithm_config, type(experiment.algorithm), experiment.algorithm.prepared
        assert cls(**config.__dict__, experiment=experiment, prepared=prepared).prerequisites == prepared.checkpoints
        with pytest.raises(TypeError, match="prepared"):  # what the step hands over is no optional extra
            cls(**config.__dict__, experiment=experiment)


#: VMAS Navigation (experiment=ci): features per agent, action dims (9 actions where discrete)
NAVIGATION_FEATURES, NAVIGATION_ACTIONS = 18, 2


def outside_sizes(algorithm):
    """``((actor's input, output), (critic's input, output))`` of an outside solo network
    for Navigation under ``algorithm`` (by its solo phase's algorithm)."""
    from benchmarl_mates.losses import DESCRIPTIONS

    solo, d, a = DESCRIPTIONS[algorithm].solo, NAVIGATION_FEATURES, NAVIGATION_ACTIONS
    actor_out = 9 if solo == "iql" else (a if solo == "iddpg" else 2 * a)
    return (d, actor_out), (d if solo == "ippo" else d + a, 1)


@pytest.fixture(scope="session")
def outside(tmp_path_factory):
    """A factory module ``solo_weights_factories`` (seeded networks: the same weights at
    every call), on ``sys.path``, and the TorchScript files of the same networks, for every
    algorithm's sizes (:func:`outside_sizes`)."""
    from benchmarl_mates.losses import DESCRIPTIONS

    folder = tmp_path_factory.mktemp("outside_weights")
    (folder / "solo_weights_factories.py").write_text(textwrap.dedent('''
        import torch
        from torch import nn

        def network(n_in, n_out, seed):
            torch.manual_seed(seed)
            return nn.Sequential(nn.Linear(n_in, 32), nn.Tanh(), nn.Linear(32, n_out))
    ''') + "".join(
        f"\ndef {role}_{n_in}_{n_out}():\n    return network({n_in}, {n_out}, {seed})\n"
        for seed, (role, n_in, n_out) in enumerate(sorted({
            (role, *size) for a in DESCRIPTIONS for role, size in zip(("actor", "critic"), outside_sizes(a))}))))
    sys.path.insert(0, str(folder))
    import solo_weights_factories

    for name in dir(solo_weights_factories):
        if name.startswith(("actor_", "critic_")):
            torch.jit.save(torch.jit.script(getattr(solo_weights_factories, name)()), folder / f"{name}.pt")
    yield folder
    sys.path.remove(str(folder))
    sys.modules.pop("solo_weights_factories", None)


def outside_networks(outside, algorithm, source):
    """``{"actor", "critic"}`` -> the ``solo.policy``/``solo.critic`` value of the
    ``outside`` networks for ``algorithm``: ``source`` ``"factory"`` (``module:function``) or
    ``"torchscript"`` (a file)."""
    (a_in, a_out), (c_in, c_out) = outside_sizes(algorithm)
    names = {"actor": f"actor_{a_in}_{a_out}", "critic": f"critic_{c_in}_{c_out}"}
    return {role: f"solo_weights_factories:{n}" if source == "factory" else str(outside / f"{n}.pt")
            for role, n in names.items()}
