"""N_i, where a task's profile says it sits in the per-agent observation, checked for what it
must be: a bool mask of the observation's shape (``TaskProfile.neighbours``), neither empty
(the adapter could learn nothing of the team) nor the whole observation (the solo policy
would read nothing of its own), constant in the single-agent counterpart over whole episodes
(nothing of the agent's own task inside it), and what moves where in a random rollout.
"""
from __future__ import annotations

from typing import Any, Dict, List, Optional, Sequence, Tuple

import torch
from torchrl.envs import EnvBase

from benchmarl_mates.tasks.counterpart import counterpart_task
from benchmarl_mates.tasks.metrics import random_episode_metrics
from benchmarl_mates.tasks.profile import TaskProfile

#: a random rollout's length for the checks: the task's episode, at most this many steps
MAX_CHECK_STEPS = 500
#: environments rolled out side by side for the checks
CHECK_ENVS = 2
#: agents of a team env whose episodes the counterpart's environments match (counterpart_envs)
MAX_MATCHED_AGENTS = 16


def neighbour_mask(profile: TaskProfile, config: Dict[str, Any], shape: Sequence[int], where: str) -> torch.Tensor:
    """``profile.neighbours(config, shape)``, refused unless a bool tensor of ``shape`` that is
    neither empty nor everything; ``where`` (task and key) starts each error."""
    shape = tuple(shape)
    mask = profile.neighbours(dict(config), shape)
    fix = "fix the profile's neighbours (TaskProfile.neighbours)"
    if not isinstance(mask, torch.Tensor) or mask.dtype != torch.bool:
        raise ValueError(f"{where}: TaskProfile.neighbours gave {type(mask).__name__}"
                         f"{'' if not isinstance(mask, torch.Tensor) else f' of {mask.dtype}'}, not a bool tensor: {fix}.")
    if tuple(mask.shape) != shape:
        raise ValueError(f"{where}: TaskProfile.neighbours gave a mask of shape {list(mask.shape)}, the per-agent "
                         f"observation has {list(shape)}: {fix} (it gets the task config and this shape).")
    if not mask.any():
        raise ValueError(f"{where}: TaskProfile.neighbours marks no feature as N_i, so the adapter could learn nothing "
                         f"of the team: {fix}, or, where the observation holds nothing of other agents, the task has no "
                         "multi-agent information for MATES to add.")
    if mask.all():
        raise ValueError(f"{where}: TaskProfile.neighbours marks every feature as N_i, so the solo policy would read "
                         f"nothing of its own (o_i is empty): {fix}.")
    return mask


def check_steps(max_steps: int) -> int:
    """The steps of a check's rollout: one episode of ``max_steps``, within :data:`MAX_CHECK_STEPS`."""
    return max(1, min(int(max_steps), MAX_CHECK_STEPS))


@torch.no_grad()
def observed(env: EnvBase, key: Tuple[str, ...], shape: Sequence[int], steps: int) -> torch.Tensor:
    """The observations ``key`` (per-agent ``shape``) of a rollout of ``steps`` random steps,
    every env, step and agent, as ``(samples, *shape)``."""
    rollout = env.rollout(steps, break_when_any_done=False)
    seen = torch.cat([rollout.get(key), rollout.get(("next", *key))], dim=0)
    return seen.reshape(-1, *shape)


def moved(seen: torch.Tensor) -> torch.Tensor:
    """Per position of the per-agent shape: whether it took more than one value in ``seen``."""
    return (seen != seen[:1]).any(0)


def check_constant_in_counterpart(seen: torch.Tensor, mask: torch.Tensor, where: str, steps: int) -> None:
    """Refuses N_i positions that change in the counterpart's observations ``seen``."""
    varies = moved(seen) & mask
    if varies.any():
        positions = ", ".join(index_ranges(varies))
        raise ValueError(
            f"{where}: the single-agent counterpart's N_i is not constant over {steps}-step episodes (it changes at "
            f"{int(varies.sum())} of its {int(mask.sum())} positions: {positions}), so those features are the "
            "agent's own, not the team's, or the counterpart is not alone. Fix the profile's neighbours "
            "(TaskProfile.neighbours) or its counterpart; without an empty neighbour view, model=solo_visible "
            "and model.adapter_init=identity still run.")


def index_ranges(mask: torch.Tensor) -> List[str]:
    """The positions of ``mask`` (any shape) as ranges: ``["0-5", "18"]`` (flat), or for a
    mask of more dims per leading index: ``["channel 1: all 121"]``."""
    if mask.dim() > 1:
        out = []
        for index, part in enumerate(mask):
            if part.any():
                count = int(part.sum())
                out.append(f"channel {index}: {'all ' if bool(part.all()) else ''}{count}"
                           f"{'' if bool(part.all()) else f' of {part.numel()}'}")
        return out
    flat = mask.nonzero().flatten().tolist()
    ranges, start = [], None
    for i, index in enumerate(flat):
        if start is None:
            start = index
        if i + 1 == len(flat) or flat[i + 1] != index + 1:
            ranges.append(str(start) if start == index else f"{start}-{index}")
            start = None
    return ranges


def counterpart_envs(team: int) -> int:
    """Counterpart environments that see as many agent-episodes as :data:`CHECK_ENVS` team
    ones of ``team`` agents (at most :data:`MAX_MATCHED_AGENTS` per team env): a feature that
    moves in the team but not alone then does so for what the team adds, not for more samples."""
    return CHECK_ENVS * max(1, min(int(team), MAX_MATCHED_AGENTS))


def check_mask_in_counterpart(task, group: str, shape: Sequence[int], mask: torch.Tensor, where: str,
                              continuous_actions: bool, envs: int = CHECK_ENVS) -> torch.Tensor:
    """:func:`check_constant_in_counterpart` on whole episodes of the built ``task``'s
    counterpart (random actions, ``envs`` environments); its observations ``(samples,
    *shape)`` are returned."""
    counterpart = counterpart_task(task)
    env = counterpart.get_env_fun(num_envs=envs, continuous_actions=continuous_actions, seed=0, device="cpu")()
    try:
        steps = check_steps(counterpart.max_steps(env))
        seen = observed(env, (group, "observation"), shape, steps)
    finally:
        env.close()
    check_constant_in_counterpart(seen, mask, where, steps)
    return seen


def team_of_one(agents: int) -> Optional[str]:
    """What a team of ``agents`` leaves of N_i, or ``None`` (a team): one agent sees no other."""
    if agents >= 2:
        return None
    return ("a team of one shows no other agent, so N_i (TaskProfile.neighbours) holds only what the counterpart "
            "shows there: the adapter learns from o_i alone, and N_i cannot be tested")


def check_mask_in_team(alone: torch.Tensor, team: torch.Tensor, mask: torch.Tensor, where: str, steps: int) -> List[str]:
    """Refuses an N_i that never moves in the team's observations ``team`` (``(samples,
    *shape)``; a team of one, or a mask where no other agent shows). Returns the notes: features
    outside the mask with N_i's signature against the counterpart's ``alone`` (constant alone,
    moving in the team: perhaps N_i left in o_i), and what could not be tested."""
    # N_i's signature outside the mask (constant alone, moving in the team) is a note: on random episodes a
    # task's own rare features show it as strongly (Discovery's target lidar: 6-44% of team trajectories moved)
    signature = ~moved(alone) & moved(team) & ~mask
    quiet = ~moved(team) & mask
    if bool(quiet[mask].all()):
        raise ValueError(f"{where}: N_i never changed in {CHECK_ENVS} team episodes of {steps} steps: the mask "
                         "(TaskProfile.neighbours) is not where the task shows other agents, or they never come "
                         "into view at this team size.")
    notes = []
    if signature.any():
        notes.append(f"o_i features {', '.join(index_ranges(signature))} are constant in the counterpart's episodes and "
                     "moved in the team's, as N_i's do: if they show other agents, add them to the N_i mask "
                     "(TaskProfile.neighbours); random episodes cannot tell, a task's own rare features do the same")
    still = ~moved(alone) & ~moved(team) & ~mask
    if still.any():
        notes.append(f"o_i features {', '.join(index_ranges(still))} never moved, alone or in the team, so they "
                     "were not tested for belonging to N_i")
    if quiet.any():
        notes.append(f"N_i features {', '.join(index_ranges(quiet))} never changed in the team's episodes")
    return notes


def check_team_episodes(task, profile: TaskProfile, group: str, shape: Sequence[int], mask: Optional[torch.Tensor],
                        alone: Optional[torch.Tensor], where: str, continuous_actions: bool) -> List[str]:
    """What a run checks of a plugin's team (as the check command does): on whole team
    episodes of the built ``task`` (random actions, :data:`CHECK_ENVS` environments), the mask
    against N_i's signature (:func:`check_mask_in_team`, with the counterpart's ``alone``; no
    mask: not checked), and the profile's episode metrics as a run reads them
    (``tasks.metrics.check_metric_table``). Returns the mask's notes, which the check prints."""
    env = task.get_env_fun(num_envs=CHECK_ENVS, continuous_actions=continuous_actions, seed=0, device="cpu")()
    try:
        steps = check_steps(task.max_steps(env))
        rollout = env.rollout(steps, break_when_any_done=False)
    finally:
        env.close()
    key = (group, "observation")
    team = torch.cat([rollout.get(key), rollout.get(("next", *key))], dim=0).reshape(-1, *shape)
    notes = check_mask_in_team(alone, team, mask, where, steps) if mask is not None else []
    random_episode_metrics(rollout, profile.episode_metrics, task.config, profile.headline, profile.lower_is_better)
    return notes
