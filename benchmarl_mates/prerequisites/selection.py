"""Which checkpoint a prerequisite run keeps (``solo.select``, ``expert.select``).

``last`` (the default, BenchMARL's ``checkpoint_at_end``): the weights the run ends with.
``best``: the weights of its best evaluation, judged by the mean episode return of
BenchMARL's evaluation rollouts, the algorithm's own objective on the run's own task (for
the solo phase: the single-agent counterpart, so no multi-agent experience picks it), which
every task has. For runs that learn and then lose it (SAC at small budgets, measured in the
README): the last checkpoint is whatever state the run happened to end in.
``best_headline``: likewise, judged by the task's headline metric (``TaskProfile.headline``,
lowest where the profile lists it in ``lower_is_better``: Navigation's steps to complete).
Each evaluation draws other episodes, so a return that hangs on where the goals fall can pick
a worse policy: solo IDDPG on Navigation (seed 0, 240k frames) completed 100% of its
evaluation episodes in 25-34 steps at 84k-168k frames, and ``best`` kept 192k, 70% in 56.
"""
from __future__ import annotations

import math
from pathlib import Path
from dataclasses import dataclass
from typing import Any, Dict, List, Optional

import torch
from tensordict import TensorDictBase

from benchmarl.experiment.callback import Callback

from benchmarl_mates.atomic_write import save_atomically
from benchmarl_mates.tasks.metrics import episode_table, EpisodeMetrics, first_episode

CHECKPOINT_SELECTIONS = ("last", "best", "best_headline")


def check_selection(select: str, where: str) -> None:
    """Refuses a ``select`` value other than :data:`CHECKPOINT_SELECTIONS`, naming ``where``."""
    if select not in CHECKPOINT_SELECTIONS:
        raise ValueError(
            f"{where}.select must be one of {CHECKPOINT_SELECTIONS}, got '{select}' (last: the "
            "checkpoint the run ends with; best: the one of its best evaluation return; "
            "best_headline: the one of its best evaluation by the task's headline metric)."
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


@dataclass(frozen=True)
class Headline:
    """A task's headline metric as what ``best_headline`` maximises (``lower_is_better``: minimises)."""

    name: str
    episode_metrics: EpisodeMetrics
    lower_is_better: bool

    def value(self, rollouts: List[TensorDictBase], config: Dict[str, Any]) -> float:
        """The metric's mean over the first episode of each rollout (``(steps,)``)."""
        return episode_table(rollouts, self.episode_metrics, config)[self.name].mean().item()


class BestEvaluationCheckpoint(Callback):
    """Keeps one checkpoint, ``<run>/checkpoints/checkpoint_<frames>.pt``: the experiment's
    state at its best evaluation, of highest :func:`evaluation_return`, or, given a
    ``headline``, of best headline metric (a tie keeps the earlier). Each is written to a
    scratch file and renamed, then the previous one is removed."""

    def __init__(self, headline: Optional[Headline] = None):
        super().__init__()
        self.headline = headline
        #: the kept checkpoint's path (``None``: none yet)
        self.path: Optional[Path] = None
        #: ``{"frames", "evaluation_return"}`` of the kept checkpoint, and with a headline its
        #: name and value (``None``: none yet)
        self.selected: Optional[Dict[str, Any]] = None
        self._best = -math.inf

    def on_evaluation_end(self, rollouts: List[TensorDictBase]):
        if not rollouts:
            return
        experiment = self.experiment
        evaluated = {"evaluation_return": evaluation_return(rollouts, list(experiment.group_map))}
        score = evaluated["evaluation_return"]
        if self.headline is not None:
            value = self.headline.value(rollouts, experiment.task.config)
            evaluated.update(headline=self.headline.name, headline_value=value)
            score = -value if self.headline.lower_is_better else value
        if not score > self._best:  # also refuses a nan score
            return
        self._best = score
        folder = Path(experiment.folder_name) / "checkpoints"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"checkpoint_{experiment.total_frames}.pt"
        save_atomically(experiment.state_dict(), path)
        if self.path is not None and self.path != path:
            self.path.unlink(missing_ok=True)
        self.path = path
        self.selected = {"frames": experiment.total_frames, **evaluated}
