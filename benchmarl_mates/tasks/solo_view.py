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

from benchmarl.environments.common import TaskClass

from benchmarl_mates.tasks.neighbours import check_mask_in_counterpart, neighbour_mask
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of


def read_solo_view(task: TaskClass, group: str, key: str, shape: Sequence[int], continuous_actions: bool) -> Dict[str, Any]:
    """``{"neighbours": bool list, "fill": float list}`` (nested, the per-agent shape of
    ``(group, key)``) for the multi-agent ``task``: N_i's positions from its profile (checked,
    ``tasks/neighbours.py``), their value from its counterpart (checked constant over an
    episode of random actions in each of two environments)."""
    name = task_name(task)
    profile = profile_of(name)
    where = f"{name} ({group}/{key})"
    if profile.neighbours is None:
        raise ValueError(
            f"{where}: the task profile does not say where N_i is in the observation, so "
            "no solo view can be made. Use model=solo_visible and model.adapter_init=identity."
        )
    neighbours = neighbour_mask(profile, task.config, shape, where)
    seen = check_mask_in_counterpart(task, group, shape, neighbours, where, continuous_actions)
    fill = torch.where(neighbours, seen[0], torch.zeros_like(seen[0]))
    return {"neighbours": neighbours.tolist(), "fill": fill.float().tolist()}
