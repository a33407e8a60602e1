"""The README command, as a user runs it: BenchMARL's own entry point, installed package."""
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from benchmarl_mates.models.solo_network import last_layer_names
from conftest import solo_tensors


def _benchmarl(tmp_path, *args, cwd=None):
    result = subprocess.run(
        [sys.executable, "-m", *args],
        cwd=cwd or tmp_path,  # by default not the repository: the installed package must be found
        env={**os.environ, "BENCHMARL_MATES_CACHE": str(tmp_path / "cache")},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def test_the_readme_command_composes_from_the_repository_root(tmp_path):
    """README's set-up runs ``benchmarl.run`` where it ran ``pip install .``: there the
    source tree comes first on ``sys.path`` and must find its configs as the wheel does."""
    result = _benchmarl(
        tmp_path, "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation", "experiment=ci",
        "--cfg", "job", cwd=Path(__file__).resolve().parents[1],
    )
    assert "train_head: true" in result.stdout  # MATES' critic, from this package's configs


def test_benchmarl_run_mates_ci(tmp_path):
    run_dir = tmp_path / "run"
    result = _benchmarl(
        tmp_path, "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
        "experiment=ci", f"hydra.run.dir={run_dir}",
    )
    assert "[benchmarl-mates] solo phase: ippo on the single-agent counterpart" in result.stdout
    assert "trainable 5,029" in result.stdout
    assert (run_dir / ".hydra" / "config.yaml").is_file()
    assert list(run_dir.glob("*/*/scalars/eval_reward_episode_reward_mean.csv"))
    (final,) = run_dir.glob("*/checkpoints/checkpoint_1200.pt")
    (solo,) = (tmp_path / "cache" / "solo").glob("*/*/checkpoints/checkpoint_1200.pt")

    state = torch.load(final, map_location="cpu", weights_only=True)["loss_agents"]
    for network in ("actor", "critic"):
        frozen = {k: v for k, v in state.items() if k.startswith(f"{network}_network_params.") and ".backbone.model." in k}
        solo_state = solo_tensors(solo, network)
        # MATES trains the critic's value head: the solo critic's last layer
        head = set(last_layer_names(solo_state)) if network == "critic" else set()
        assert len(frozen) == 6 and len(head) == (2 if network == "critic" else 0)
        for key, value in frozen.items():
            suffix = key.split("backbone.model.", 1)[1]
            ((solo_key, solo_value),) = [(k, v) for k, v in solo_state.items() if k.endswith(suffix)]
            assert torch.equal(value, solo_value) != (solo_key in head), key

    # BenchMARL's own evaluate entry point reloads the MATES run (solo phase reused).
    evaluated = _benchmarl(tmp_path, "benchmarl.evaluate", str(final))
    assert "solo phase reused" in evaluated.stdout
    assert "solo phase:" not in evaluated.stdout


@pytest.mark.parametrize(
    # both slow: ISAC trains in-process in the default suite (test_methods.py), and the smoke tier runs this command
    "task,count", [pytest.param("vmas/navigation", "8,189", marks=pytest.mark.slow),
                   pytest.param("vmas/discovery_lidar", "13,220", marks=pytest.mark.slow)]
)
def test_benchmarl_run_mates_isac_ci(tmp_path, task, count):
    run_dir = tmp_path / "run"
    result = _benchmarl(
        tmp_path, "benchmarl.run", "algorithm=isac", "model=mates", f"task={task}",
        "experiment=ci", f"hydra.run.dir={run_dir}",
    )
    assert "[benchmarl-mates] solo phase: isac on the single-agent counterpart" in result.stdout
    assert f"trainable {count}" in result.stdout
    assert list(run_dir.glob("*/checkpoints/checkpoint_1200.pt"))


@pytest.mark.slow  # the POGEMA cell trains in-process in the default suite (test_methods.py)
def test_benchmarl_run_mates_pogema_ci(tmp_path):
    run_dir = tmp_path / "run"
    result = _benchmarl(
        tmp_path, "benchmarl.run", "algorithm=ippo", "model=mates", "task=pogema/lifelong",
        "experiment=ci", "task.num_agents=4", "task.size=12", "task.episode_length=20",
        f"hydra.run.dir={run_dir}",
    )
    assert "[benchmarl-mates] solo phase: ippo on the single-agent counterpart of pogema/lifelong" in result.stdout
    assert "trainable 8,931" in result.stdout
    (throughput,) = run_dir.glob("*/*/scalars/eval_agents_throughput.csv")
    assert throughput.read_text().strip()


def test_an_error_ends_with_the_packages_message(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
         "experiment=ci", f"solo.checkpoint={tmp_path}/missing.pt", f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
        env={**os.environ, "BENCHMARL_MATES_CACHE": str(tmp_path / "cache")},
    )
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert lines[-2].endswith(f"Checkpoint not found: {tmp_path}/missing.pt: point solo.checkpoint at a readable BenchMARL "
                              "checkpoints/checkpoint_<frames>.pt of one solo run (a policy trained alone on the task's "
                              "single-agent counterpart), or leave it unset to train (or reuse) the solo run."), lines[-3:]
    assert "object_type" not in result.stderr  # not a config-resolver traceback


@pytest.mark.parametrize(
    "task,override,message",
    [
        ("vmas/navigation", "task.n_agents=0", "benchmarl_mates: task.n_agents=0: vmas/navigation needs at least one agent"),
        ("pogema/lifelong", "task.num_agents=0", "benchmarl_mates: task.num_agents=0: pogema/lifelong needs at least one agent"),
    ],
)
def test_a_team_of_no_agents_stops_before_the_environment_is_built(tmp_path, task, override, message):
    # Classic MARL too: the check belongs to the task, and runs before BenchMARL builds the env
    result = subprocess.run(
        [sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=layers/mlp", f"task={task}",
         "experiment=ci", override, f"hydra.run.dir={tmp_path / 'run'}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 1
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith(message), lines[-3:]
    assert "AssertionError" not in result.stderr
    assert not list(tmp_path.rglob("*.pt"))
