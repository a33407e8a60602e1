"""Tiny MATES experiments (CI preset, a few iterations) shared by the tests."""
import os

import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides


@pytest.fixture(scope="session", autouse=True)
def solo_cache(tmp_path_factory):
    """Every solo phase of the test session trains into (and is reused from) one tmp cache."""
    cache = tmp_path_factory.mktemp("solo_cache")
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
    state = torch.load(checkpoint, map_location="cpu", weights_only=False)["loss_agents"]
    prefix = f"{network}_network_params."  # actor, critic or qvalue
    return {
        k[len(prefix):]: v
        for k, v in state.items()
        if k.startswith(prefix) and not k[len(prefix):].startswith("__")
    }
