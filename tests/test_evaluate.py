"""Team-size evaluation of a run's final policy (``python -m benchmarl_mates.evaluate``)."""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from benchmarl_mates.checkpoints import CheckpointError, load_checkpoint
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.prerequisites.record import read_prerequisites
from benchmarl_mates.evaluate import (
    evaluate_team_sizes, latest_checkpoint, load_policy, main, run_overrides,
)


def _hydra_run(tmp_path, *overrides, algorithm="ippo"):
    run = tmp_path / "run"
    subprocess.run(
        [sys.executable, "-m", "benchmarl.run", f"algorithm={algorithm}", "task=vmas/navigation", "experiment=ci",
         *overrides, f"hydra.run.dir={run}"],
        cwd=tmp_path, check=True, capture_output=True, timeout=900, env=dict(os.environ),
    )
    return run


@pytest.fixture(scope="module")
def mates_run(tmp_path_factory):
    """One ``benchmarl.run`` MATES run at CI size: tests that write into it take a copy."""
    return _hydra_run(tmp_path_factory.mktemp("mates_run"), "model=mates")


@pytest.mark.parametrize("model", ["mates", "r2bc"])
def test_a_run_is_evaluated_at_other_team_sizes_without_training(tmp_path, solo_cache, mates_run, model, capsys):
    if model == "mates":
        run = tmp_path / "run"
        shutil.copytree(mates_run, run)
    else:
        run = _hydra_run(tmp_path, f"model={model}")
    checkpoint = latest_checkpoint(run)
    overrides, config_name = run_overrides(checkpoint.parent.parent)
    assert config_name == "config"
    kinds = {"mates": ["solo"], "r2bc": ["expert"]}[model]
    assert sorted(o.split(".")[0] for o in overrides if ".checkpoint=" in o) == kinds
    recorded = {name: (Path(r["path"]).stat().st_mtime_ns, r["sha256"]) for name, r in read_prerequisites(
        checkpoint.parent.parent).items()}
    capsys.readouterr()

    main([str(run), "--n-agents", "2", "8", "--episodes", "3"])

    # by this process's own words and files: the cache is shared with the other xdist workers, which train into it
    assert not re.search(r"\] (solo|expert) phase: ", capsys.readouterr().out), "a prerequisite trained again"
    assert {name: (Path(r["path"]).stat().st_mtime_ns, r["sha256"]) for name, r in read_prerequisites(
        checkpoint.parent.parent).items()} == recorded
    (out,) = run.glob("*/team_sizes")
    results = json.loads((out / "team_sizes.json").read_text())
    assert results["headline"] == "steps_to_complete"
    assert sorted(results["metrics"]) == ["2", "8"]
    for row in results["metrics"].values():
        assert set(row) == {"steps_to_complete", "completion", "collisions"}
        assert all(stats["n"] == 3 and len(stats["values"]) == 3 for stats in row.values())
    assert (out / "team_sizes.csv").read_text().startswith("n_agents,metric,mean,ci95,n")
    assert (out / "team_sizes.png").stat().st_size > 0


@pytest.mark.parametrize("algorithm,extra", [
    ("mappo", []), pytest.param("qmix", ["experiment.prefer_continuous_actions=false"], marks=pytest.mark.slow),
])
def test_a_centralised_critic_or_mixer_stays_behind_at_other_team_sizes(tmp_path, algorithm, extra):
    """What a centralised critic (or QMIX's mixer) reads grows with the team: at another
    size the policy's tensors load alone, exactly, and the policy is evaluated."""
    run = _hydra_run(tmp_path, "model=mates", *extra, algorithm=algorithm)
    checkpoint = latest_checkpoint(run)
    overrides = run_overrides(checkpoint.parent.parent)[0]
    experiment = experiment_from_overrides([*overrides, "task.n_agents=5", f"experiment.save_folder={tmp_path}"])
    load_policy(experiment, checkpoint)
    saved = load_checkpoint(checkpoint)["loss_agents"]
    policy = "actor_network_params." if algorithm == "mappo" else "local_value_network_params."
    loaded = experiment.losses["agents"].state_dict()
    shared = [k for k, v in saved.items() if k.startswith(policy) and isinstance(v, torch.Tensor)]
    assert shared and all(torch.equal(loaded[k], saved[k]) for k in shared)
    # the policy alone loads only for a shape the team size changed, not for any fault: a
    # checkpoint missing a critic tensor is refused (TensorDictParams would keep random values)
    state = torch.load(checkpoint, weights_only=True)  # a copy: load_checkpoint's is shared
    critic_key = next(k for k, v in state["loss_agents"].items() if not k.startswith(policy) and isinstance(v, torch.Tensor)
                      and v.dim() > 0)
    del state["loss_agents"][critic_key]
    damaged = tmp_path / "damaged" / "checkpoint_0.pt"
    damaged.parent.mkdir()
    torch.save(state, damaged)
    with pytest.raises(CheckpointError, match=rf"does not hold this method's networks for group 'agents' \(missing \['{critic_key}'\]"):
        load_policy(experiment, damaged)
    state = torch.load(checkpoint, weights_only=True)  # a policy tensor of another shape: no team size explains it
    state["loss_agents"][shared[0]] = torch.zeros(3)
    torch.save(state, damaged)
    with pytest.raises(CheckpointError, match="does not load into this method at 5 agents"):
        load_policy(experiment, damaged)
    main([str(run), "--n-agents", "2", "5", "--episodes", "2"])
    (out,) = run.glob("*/team_sizes")
    assert sorted(json.loads((out / "team_sizes.json").read_text())["metrics"]) == ["2", "5"]


def test_the_loaded_policy_is_the_trained_one_at_another_team_size(tmp_path, mates_run):
    checkpoint = latest_checkpoint(mates_run)
    experiment = experiment_from_overrides(
        [*run_overrides(checkpoint.parent.parent)[0], "task.n_agents=12", f"experiment.save_folder={tmp_path}"]
    )
    load_policy(experiment, checkpoint)
    saved = load_checkpoint(checkpoint)["loss_agents"]
    loaded = experiment.losses["agents"].state_dict()
    assert loaded.keys() == saved.keys()
    tensors = [name for name, value in loaded.items() if isinstance(value, torch.Tensor)]
    assert len(tensors) > 10
    for name in tensors:
        assert torch.equal(loaded[name], saved[name]), name


def test_records_that_do_not_compose_are_refused_naming_them_not_a_setting_never_given(tmp_path, mates_run, capsys):
    """prerequisites.json becomes settings of the rebuilt run; an entry added by hand that does
    not compose with them (an outside critic beside the solo checkpoint) is refused in one
    line naming the records, not as a setting the user never gave."""
    run = tmp_path / "run"
    shutil.copytree(mates_run, run)
    (record,) = run.rglob("prerequisites.json")
    entries = json.loads(record.read_text())
    entries["solo.critic"] = {"source": "mypkg.mod:make", "state_sha256": "0" * 64}
    record.write_text(json.dumps(entries))
    with pytest.raises(SystemExit):
        main([str(run), "--n-agents", "2", "--episodes", "1"])
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert re.search(r"error: The run of .*checkpoint_\d+.pt does not build again from what it recorded \(its .hydra "
                     r"folder and .*prerequisites.json\): .*solo.critic.* Restore them, or train the run again\.$", error), error


def test_a_method_without_training_is_evaluated_from_overrides(tmp_path):
    results = evaluate_team_sizes(
        ["algorithm=ippo", "model=random", "task=vmas/navigation", "experiment=ci"],
        None, sizes=[2, 4], episodes=2, seed=5,
    )
    assert sorted(results["metrics"]) == [2, 4]
    assert results["metrics"][4]["completion"]["n"] == 2


def test_a_run_without_hydra_metadata_names_the_fix(tmp_path):
    experiment = experiment_from_overrides(
        ["algorithm=ippo", "model=layers/mlp", "task=vmas/navigation", "experiment=ci",
         f"experiment.save_folder={tmp_path}"]
    )
    experiment.run()
    with pytest.raises(FileNotFoundError, match="was not started through Hydra .* --overrides"):
        run_overrides(latest_checkpoint(tmp_path).parent.parent)
