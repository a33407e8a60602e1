"""``python -m benchmarl_mates.check``: every shipped task passes, without training, and a
task or profile that cannot work is named with the field that fixes it."""
import pytest
import torch

from benchmarl_mates.check import main


@pytest.mark.parametrize("task, split", [
    ("vmas/navigation", ["o_i           6  0-5", "N_i          12  6-17"]),
    ("vmas/discovery_lidar", ["o_i          19  0-18", "N_i          12  19-30"]),
    ("pogema/lifelong", ["o_i         121  channel 0: all 121", "N_i         121  channel 1: all 121"]),
])
def test_every_shipped_task_passes_the_check_and_shows_its_feature_split(tmp_path, capsys, task, split):
    assert main([f"task={task}"]) == 0
    out = capsys.readouterr().out
    assert all(f"[check]   {row}" in out for row in split), out
    assert "counterpart (TaskProfile.counterpart): one agent" in out and ": ok" in out
    assert "all checks passed: MATES can run on this task" in out
    assert not list(tmp_path.rglob("*.pt"))


def test_the_check_takes_the_runs_overrides(capsys):
    assert main(["task=vmas/navigation", "algorithm=iql", "task.n_agents=5"]) == 0
    out = capsys.readouterr().out
    assert "task=vmas/navigation under algorithm=iql: discrete actions, team of 5 (task.n_agents)" in out


@pytest.mark.parametrize("overrides, mask, message", [
    (["task=vmas/balance"], None, r"problem: Task 'vmas/balance' has no single-agent counterpart .* benchmarl_mates.tasks "
                                  r"entry points .* python -m benchmarl_mates.check task=vmas/balance"),
    (["task=vmas/navigation", "task.n_agents=0"], None, r"problem: task.n_agents=0: vmas/navigation needs at least one agent"),
    (["task=vmas/navigation", "algorithm=qmix", "model=mates_nh"], None, r"problem: model=mates_nh does not run under algorithm=qmix"),
    (["task=vmas/navigation"], lambda shape: torch.ones(12, dtype=torch.bool),
     r"problem: vmas/navigation \(agents/observation\): TaskProfile.neighbours gave a mask of shape \[12\], the per-agent observation has \[18\]"),
    (["task=vmas/navigation"], lambda shape: torch.zeros(shape, dtype=torch.bool),
     r"TaskProfile.neighbours marks no feature as N_i, so the adapter could learn nothing of the team"),
    (["task=vmas/navigation"], lambda shape: torch.arange(shape[-1]) >= 5,  # one off: the goal's second number
     r"counterpart's N_i is not constant over 100-step episodes \(it changes at 1 of its 13 positions: 5\)"),
    (["task=vmas/navigation"], lambda shape: (torch.arange(shape[-1]) < 2) | (torch.arange(shape[-1]) > 16),  # position only
     r"counterpart's N_i is not constant"),
    # the N_i tests look at N_i's features: alone, the agent lidar never changes
    (["task=vmas/navigation", "task.n_agents=1"], None, r"problem: task.n_agents=1: a team of one shows no other agent, so N_i "
     r"\(TaskProfile.neighbours\) .* cannot be tested; check the team you train \(task.n_agents=2 or more\)\."),
    # what a run refuses, the check refuses
    (["task=vmas/navigation", "experiment.max_n_frames=0"], None, r"problem: experiment.max_n_frames=0: must be a whole number >= 1"),
    (["task=vmas/navigation", "model.lr=-1"], None, r"problem: model.lr=-1: must be a number > 0"),
])
def test_the_check_names_each_problem_with_its_field(monkeypatch, capsys, overrides, mask, message):
    import re

    from benchmarl_mates.tasks import vmas

    if mask is not None:
        monkeypatch.setattr(vmas, "_trailing", lambda shape, start: mask(shape))
    assert main(overrides) == 1
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert "all checks passed" not in err


def test_the_check_refuses_a_lower_is_better_metric_the_task_does_not_give(monkeypatch, capsys):
    import dataclasses

    from benchmarl_mates.tasks import registry

    profile = dataclasses.replace(registry.PROFILES["vmas/navigation"], lower_is_better=("steps", "collisions"))
    monkeypatch.setitem(registry.PROFILES, "vmas/navigation", profile)
    assert main(["task=vmas/navigation"]) == 1
    err = capsys.readouterr().err
    assert "TaskProfile.lower_is_better names ['steps'], which episode_metrics does not give" in err, err


def test_two_identical_checks_print_the_same(capsys):
    assert main(["task=vmas/navigation"]) == 0
    first = capsys.readouterr().out
    assert main(["task=vmas/navigation"]) == 0
    assert capsys.readouterr().out == first


def test_n_i_left_in_o_i_is_named_where_it_shows_n_is_signature(monkeypatch, capsys):
    """Half of Navigation's agent lidar (6-11) left in o_i: the rays that saw another agent in the
    team's episodes and never alone are named. A note, not a failure: on random episodes the
    task's own rare features show the same signature (Discovery's target lidar)."""
    import re

    from benchmarl_mates.tasks import vmas

    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.arange(shape[-1]) >= 12)
    assert main(["task=vmas/navigation"]) == 0
    out = capsys.readouterr().out
    named = re.search(r"note: o_i features ([0-9, -]+) are constant in the counterpart's episodes and moved in the team's, "
                      r"as N_i's do: if they show other agents, add them to the N_i mask", out)
    assert named, out
    positions = {int(p) for part in named.group(1).split(", ") for p in range(int(part.split("-")[0]), int(part.split("-")[-1]) + 1)}
    assert positions and positions <= set(range(6, 12))
