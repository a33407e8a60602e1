"""Which checkpoint a prerequisite run keeps (``solo.select``, ``expert.select``).

``last`` (the default, BenchMARL's ``checkpoint_at_end``): the weights the run ends with.
``best``: the weights of its best evaluation, judged by the mean episode return of
BenchMARL's evaluation rollouts, the algorithm's own objective on the run's own task (for
the solo phase: the single-agent counterpart, so no multi-agent experience picks it), which
every task has. For runs that learn and then lose it (SAC at small budgets, measured in the
README): the last checkpoint is whatever state the run happened to end in.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List, Optional

import torch
from tensordict import TensorDictBase

from benchmarl.experiment.callback import Callback

from benchmarl_mates.atomic_write import save_atomically
from benchmarl_mates.tasks.metrics import first_episode

CHECKPOINT_SELECTIONS = ("last", "best")


def check_selection(select: str, where: str) -> None:
    """Refuses a ``select`` value other than :data:`CHECKPOINT_SELECTIONS`, naming ``where``."""
    if select not in CHECKPOINT_SELECTIONS:
        raise ValueError(
            f"{where}.select must be one of {CHECKPOINT_SELECTIONS}, got '{select}' (last: the "
            "checkpoint the run ends with; best: the one of its best evaluation return)."
        )


def evaluation_return(rollouts: List[TensorDictBase], groups: List[str]) -> float:
    """The mean over episodes and groups of each episode's return: the rewards up to the
    first global done, summed over steps and averaged over agents (as BenchMARL logs
    ``eval/reward/episode_reward_mean``). Each rollout is ``(steps,)``."""
    returns = []
    for rollout in rollouts:
        episode = first_episode(rollout)
        per_group = []
        for group in groups:
            reward = episode.get(("next", group, "reward"), None)
            if reward is None:  # a task with one shared reward
                reward = episode.get(("next", "reward"))
            per_group.append(reward.sum(0).mean())
        returns.append(torch.stack(per_group).mean())
    return torch.stack(returns).mean().item()


class BestEvaluationCheckpoint(Callback):
    """Keeps one checkpoint, ``<run>/checkpoints/checkpoint_<frames>.pt``: the experiment's
    state at its evaluation of highest :func:`evaluation_return` (a tie keeps the earlier).
    Each is written to a scratch file and renamed, then the previous one is removed."""

    def __init__(self):
        super().__init__()
        #: the kept checkpoint's path (``None``: none yet)
        self.path: Optional[Path] = None
        #: ``{"frames", "evaluation_return"}`` of the kept checkpoint (``None``: none yet)
        self.selected: Optional[Dict[str, float]] = None

    def on_evaluation_end(self, rollouts: List[TensorDictBase]):
        if not rollouts:
            return
        experiment = self.experiment
        score = evaluation_return(rollouts, list(experiment.group_map))
        best = -math.inf if self.selected is None else self.selected["evaluation_return"]
        if not score > best:  # also refuses a nan return
            return
        folder = Path(experiment.folder_name) / "checkpoints"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"checkpoint_{experiment.total_frames}.pt"
        save_atomically(experiment.state_dict(), path)
        if self.path is not None and self.path != path:
            self.path.unlink(missing_ok=True)
        self.path = path
        self.selected = {"frames": experiment.total_frames, "evaluation_return": score}
