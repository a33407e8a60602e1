"""The adapter inspection (``python -m benchmarl_mates.inspection``) on a CI-size MATES run,
and the adapter bypass it rests on."""
import csv
import subprocess
import sys

import pytest
import torch
from tensordict import TensorDict

from benchmarl_mates.inspection import actor_adapter, main
from conftest import ci_overrides


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory):
    """A MATES run of ``benchmarl.run`` at CI size with a team of 4, not the task's default 3
    (its Hydra record is what the inspection reads)."""
    folder = tmp_path_factory.mktemp("run")
    done = subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
                           "experiment=ci", "task.n_agents=4"], cwd=folder, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    (experiment,) = [p.parent for p in folder.rglob("config.pkl")]  # in Hydra's output folder
    return experiment


def test_the_inspection_writes_what_the_adapter_does_by_neighbour_distance(trained_run, tmp_path, capsys):
    main([str(trained_run), "--episodes", "4", "--out", str(tmp_path)])
    rows = list(csv.DictReader(open(tmp_path / "inspection.csv")))
    quantities = {r["quantity"] for r in rows}
    assert quantities == {"|C(o) - o|, own state", "|C(o) - o|, goal", "|C(o) - o|, N_i",
                          "action difference |a_MATES - a_solo|", "towards the goal, MATES pi_solo(C(o))",
                          "towards the goal, without the adapter pi_solo(o)"}
    bins = {r["distance_bin"] for r in rows}
    assert "none in view" in bins and len(bins) > 1  # some states have a neighbour in lidar range
    for row in rows:  # the adapter trained: it changes the input somewhere, not by much
        assert int(row["n"]) > 0 and float(row["ci95"]) >= 0
    assert any(float(r["mean"]) > 0 for r in rows if r["quantity"].startswith("|C(o) - o|"))
    assert (tmp_path / "inspection.png").stat().st_size > 10_000
    assert "written to" in capsys.readouterr().out


def test_the_run_is_rebuilt_at_its_training_team_size_unless_told(trained_run):
    from benchmarl_mates.evaluate import latest_checkpoint
    from benchmarl_mates.inspection import rebuild

    checkpoint = latest_checkpoint(trained_run)
    assert rebuild(checkpoint).task.config["n_agents"] == 4
    assert rebuild(checkpoint, n_agents=2).task.config["n_agents"] == 2


def test_a_run_without_an_adapter_is_refused(tmp_path):
    from benchmarl_mates.compose import experiment_from_overrides

    experiment = experiment_from_overrides(ci_overrides(tmp_path, "solo_visible"))
    with pytest.raises(ValueError, match=r"has 0 MATES adapters, so there is no adapter to inspect.*model=mates"):
        actor_adapter(experiment)


@torch.no_grad()
def test_the_bypassed_adapter_is_the_solo_policy(tmp_path):
    """pi_MATES with C_phi bypassed acts as model=solo_visible (the frozen solo policy on o)."""
    from benchmarl_mates.compose import experiment_from_overrides
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    mates = experiment_from_overrides(ci_overrides(tmp_path, "mates"))
    solo = experiment_from_overrides(ci_overrides(tmp_path, "solo_visible"))
    model = actor_adapter(mates)
    for param in model.adapter.parameters():
        param.add_(torch.randn_like(param))  # an adapter that does something
    observation = mates.observation_spec["agents", "observation"].rand((5,))
    batch = TensorDict({("agents", "observation"): observation}, batch_size=[5])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        adapted = mates.policy(batch.clone())["agents", "action"]
        with model.adapter_disabled():
            bypassed = mates.policy(batch.clone())["agents", "action"]
        plain = solo.policy(batch.clone())["agents", "action"]
    assert torch.equal(bypassed, plain) and not torch.allclose(adapted, plain)
    assert isinstance(model.adapter, torch.nn.Module) and sum(p.numel() for p in model.adapter.parameters()) == 2_386


def test_navigation_goal_direction_points_from_the_agent_to_its_goal():
    """VMAS' observation holds position minus goal: the inspection's "towards the goal" must
    be the other way, checked on a real environment's agents and goals."""
    from vmas import make_env

    from benchmarl_mates.tasks.registry import profile_of

    env = make_env("navigation", num_envs=4, n_agents=3, seed=0)
    observations = torch.stack(env.reset(), dim=1)  # (envs, agents, 18)
    towards = profile_of("vmas/navigation").inspection.goal(observations)
    for i, agent in enumerate(env.agents):
        assert torch.allclose(towards[:, i], agent.goal.state.pos - agent.state.pos, atol=1e-5)


def test_a_discrete_q_value_run_is_pictured_without_goal_components(tmp_path, capsys):
    # QMIX acts in action indices: whether the adapter changed the action is shown, the goal
    # components (which need a direction) are left out, and the line says so
    from benchmarl_mates.compose import experiment_from_overrides
    from benchmarl_mates.inspection import compare, held_out_states

    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation", "experiment.prefer_continuous_actions=false")
    overrides[0] = "algorithm=qmix"
    experiment = experiment_from_overrides(overrides)
    compared = compare(experiment, held_out_states(experiment, episodes=2, seed=1000))
    assert set(compared) == {"distance", "|C(o) - o|, own state", "|C(o) - o|, goal", "|C(o) - o|, N_i",
                             "action changed (share of states)"}
    assert "discrete actions are indices, not directions, so the goal components are not drawn" in capsys.readouterr().out
