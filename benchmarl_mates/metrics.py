"""The paper's task metrics of an experiment's policy on held-out episodes: fresh
environments seeded apart from training, deterministic actions, one episode each."""
from __future__ import annotations

from typing import Dict

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl.experiment import Experiment

from benchmarl_mates.tasks.metrics import episode_table
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of


@torch.no_grad()
def held_out_metrics(experiment: Experiment, episodes: int = 30, seed: int = 1000) -> Dict[str, torch.Tensor]:
    """``{metric: (episodes,)}``: ``episodes`` parallel environments of ``experiment``'s task
    (seed ``seed``), on its sampling device, each rolled for one episode with
    ``experiment.policy`` deterministically; the task profile's episode metrics."""
    task = experiment.task
    env = task.get_env_fun(
        num_envs=episodes,
        continuous_actions=experiment.continuous_actions,
        seed=seed,
        device=experiment.config.sampling_device,
    )()
    try:
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            rollout = env.rollout(
                experiment.max_steps, experiment.policy, break_when_any_done=False, auto_cast_to_device=True
            )
    finally:
        env.close()
    return episode_table(list(rollout.unbind(0)), profile_of(task_name(task)).episode_metrics, task.config)
