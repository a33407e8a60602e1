"""The solo view of a task's observation: where N_i sits (the task's profile says) and
what the single-agent counterpart shows there (read from the counterpart itself).

The Solo baseline and MATES' ``adapter_init=solo_view`` replace N_i by that value, so the
frozen solo network sees what it saw in training: the paper's Solo "without access to
neighboring-agent information". Shapes: ``neighbours`` and ``fill`` have the per-agent
observation shape.
"""
from __future__ import annotations

from typing import Any, Dict, Sequence

import torch
from torchrl.envs import EnvBase

from benchmarl.environments.common import TaskClass

from benchmarl_mates.tasks.counterpart import counterpart_task
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of

#: steps rolled out (random actions) in the counterpart to check that N_i's value is constant
CHECK_STEPS = 5
CHECK_ENVS = 2


def _constant_value(env: EnvBase, key: Sequence[str], neighbours: torch.Tensor, where: str) -> torch.Tensor:
    rollout = env.rollout(CHECK_STEPS, break_when_any_done=False)
    seen = torch.cat([rollout.get(tuple(key)), rollout.get(("next", *key))], dim=-len(neighbours.shape) - 2)
    seen = seen.reshape(-1, *neighbours.shape)
    first = seen[0]
    varies = ((seen != first) & neighbours).any(0)
    if varies.any():
        raise ValueError(
            f"{where}: the single-agent counterpart's N_i is not constant (it changes at "
            f"{int(varies.sum())} of its {int(neighbours.sum())} positions), so there is no "
            "empty neighbour view to show the solo network. Use model=solo_visible and "
            "model.adapter_init=identity, or fix the task profile's neighbours."
        )
    return torch.where(neighbours, first, torch.zeros_like(first))


def read_solo_view(task: TaskClass, group: str, key: str, shape: Sequence[int], continuous_actions: bool) -> Dict[str, Any]:
    """``{"neighbours": bool list, "fill": float list}`` (nested, the per-agent shape of
    ``(group, key)``) for the multi-agent ``task``: N_i's positions from its profile, their
    value from its counterpart (checked constant over a short random rollout)."""
    name = task_name(task)
    profile = profile_of(name)
    where = f"{name} ({group}/{key})"
    if profile.neighbours is None:
        raise ValueError(
            f"{where}: the task profile does not say where N_i is in the observation, so "
            "no solo view can be made. Use model=solo_visible and model.adapter_init=identity."
        )
    neighbours = profile.neighbours(dict(task.config), tuple(shape))
    env = counterpart_task(task).get_env_fun(
        num_envs=CHECK_ENVS, continuous_actions=continuous_actions, seed=0, device="cpu"
    )()
    try:
        fill = _constant_value(env, (group, key), neighbours, where)
    finally:
        env.close()
    return {"neighbours": neighbours.tolist(), "fill": fill.float().tolist()}
