"""The paper's task metrics: hand-made episodes, and what a run logs (csv, marl-eval json)."""
import json

import pytest
import torch
from tensordict import TensorDict

from benchmarl_mates.tasks.metrics import contacts, first_episode
from benchmarl_mates.tasks.vmas import discovery_episode, navigation_episode


def _episode(steps, n_agents, done_at=None, positions=None, covered=None):
    done = torch.zeros(steps, 1, dtype=torch.bool)
    if done_at is not None:
        done[done_at] = True
    observation = torch.zeros(steps, n_agents, 18)
    if positions is not None:
        observation[..., :2] = positions
    agents = {"observation": observation}
    if covered is not None:
        agents["info"] = {"targets_covered": covered}
    return TensorDict({"next": {"done": done, "agents": TensorDict(agents, [steps, n_agents])}}, [steps])


def test_an_episode_is_cut_at_its_first_done():
    assert first_episode(_episode(10, 2, done_at=6)).batch_size == (7,)
    assert first_episode(_episode(10, 2)).batch_size == (10,)


def test_contacts_count_close_pairs_once_per_step():
    positions = torch.tensor([[[0.0, 0.0], [0.05, 0.0], [1.0, 1.0]]]).expand(4, 3, 2)
    assert contacts(positions, 0.1).item() == 4  # one pair, four steps
    assert contacts(positions, 0.01).item() == 0


def test_navigation_episode_completed_early():
    positions = torch.zeros(10, 2, 2)
    positions[:, 1, 0] = 1.0  # far apart: no collision
    positions[:2, 1, 0] = 0.1  # 0.1 apart at the first two steps: radius 0.1 -> contact
    metrics = navigation_episode(first_episode(_episode(10, 2, done_at=6, positions=positions)), {"max_steps": 100})
    assert {k: v.item() for k, v in metrics.items()} == {
        "steps_to_complete": 7.0, "completion": 1.0, "collisions": 2.0}


def test_navigation_episode_that_runs_out_of_steps_counts_max_steps():
    metrics = navigation_episode(first_episode(_episode(20, 2, done_at=19)), {"max_steps": 20})
    assert metrics["completion"].item() == 0.0
    assert metrics["steps_to_complete"].item() == 20.0


def test_discovery_counts_targets_covered_over_the_episode():
    covered = torch.tensor([0, 1, 0, 2, 1]).unsqueeze(-1).expand(5, 3)  # the same for every agent
    positions = torch.rand(5, 3, 2) * 10
    metrics = discovery_episode(_episode(5, 3, positions=positions, covered=covered), {})
    assert metrics["targets_covered"].item() == 4.0


@pytest.mark.parametrize(
    "task,metrics",
    [("vmas/navigation", {"steps_to_complete", "completion", "collisions"}),
     ("vmas/discovery_lidar", {"targets_covered", "collisions"})],
)
def test_a_run_logs_the_task_metrics_in_csv_and_json(build, tmp_path, task, metrics):
    experiment = build("mates", task, "experiment.create_json=true", "experiment.evaluation_episodes=3")
    experiment.run()
    scalars = {p.stem for p in tmp_path.rglob("scalars/eval_agents_*.csv")}
    assert {f"eval_agents_{m}" for m in metrics} <= scalars
    (log,) = [p for p in tmp_path.rglob("*.json") if "absolute_metrics" in p.read_text()]
    runs = json.loads(log.read_text())
    (seed_data,) = [s for env in runs.values() for t in env.values() for a in t.values() for s in a.values()]
    steps = [v for k, v in seed_data.items() if k.startswith("step_")]
    assert steps and all(len(step[m]) == 3 for step in steps for m in metrics)
