"""The paper's task metrics (Section V-A), not rewards, logged at every BenchMARL evaluation.

A task's *episode metrics* map one evaluation rollout (``(steps,)``, BenchMARL's keys) and
the task config to named floats; :class:`TaskMetricsLogger` logs their means over the
evaluation's episodes as ``eval/agents/<name>`` (every BenchMARL logger), and the
per-episode values into the marl-eval json when ``experiment.create_json`` is on. All
arithmetic stays on the rollout's device.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Sequence

import torch
from tensordict import TensorDictBase

from benchmarl.experiment.callback import Callback

EpisodeMetrics = Callable[[TensorDictBase, Dict[str, Any]], Dict[str, torch.Tensor]]


def first_episode(rollout: TensorDictBase) -> TensorDictBase:
    """``rollout`` ``(steps,)`` up to and including its first global done (whole if none)."""
    done = rollout["next", "done"].reshape(rollout.batch_size[0], -1).any(-1)
    ends = done.nonzero()
    return rollout[: int(ends[0, 0]) + 1] if ends.numel() else rollout


def check_metric_table(table: Any, headline: str, lower_is_better: Sequence[str]) -> Dict[str, float]:
    """One episode's metric table (what ``TaskProfile.episode_metrics`` returned) as floats,
    refused with a ``ValueError`` naming the profile field unless it is a dict of finite scalar
    tensors holding the ``headline`` and every name of ``lower_is_better``."""
    if not isinstance(table, dict) or headline not in table:
        names = sorted(table) if isinstance(table, dict) else type(table).__name__
        raise ValueError(f"TaskProfile.episode_metrics gave {names}, without the headline "
                         f"'{headline}' (TaskProfile.headline): return a dict holding it.")
    unknown = sorted(set(lower_is_better) - set(table))
    if unknown:
        raise ValueError(f"TaskProfile.lower_is_better names {unknown}, which episode_metrics does not give "
                         f"(it gives {sorted(table)}): list only metrics it returns.")
    for name, value in table.items():
        if not isinstance(value, torch.Tensor) or value.numel() != 1 or not math.isfinite(float(value)):
            raise ValueError(f"TaskProfile.episode_metrics' '{name}' is {value!r}: each metric must be a "
                             "finite scalar tensor of the episode (it gets the episode's rollout, BenchMARL's "
                             "keys, and the task config).")
    return {name: float(value) for name, value in table.items()}


def random_episode_metrics(rollout: TensorDictBase, metrics: EpisodeMetrics, config: Dict[str, Any], headline: str,
                           lower_is_better: Sequence[str]) -> Dict[str, float]:
    """The metrics of each env's first episode of ``rollout`` ``(envs, steps)``, each table
    checked (:func:`check_metric_table`), averaged over the envs."""
    values: Dict[str, List[float]] = {}
    for episode in rollout.unbind(0):
        for name, value in check_metric_table(metrics(first_episode(episode), config), headline, lower_is_better).items():
            values.setdefault(name, []).append(value)
    return {name: sum(v) / len(v) for name, v in values.items()}


def contacts(positions: torch.Tensor, distance: float) -> torch.Tensor:
    """Agent pairs closer than ``distance`` (centre to centre), summed over steps.

    ``positions``: ``(steps, n_agents, 2)`` -> a scalar tensor."""
    gaps = torch.cdist(positions, positions)
    pairs = torch.triu(torch.ones_like(gaps[0], dtype=torch.bool), diagonal=1)
    return ((gaps < distance) & pairs).sum().float()


def episode_table(
    rollouts: List[TensorDictBase], metrics: EpisodeMetrics, config: Dict[str, Any]
) -> Dict[str, torch.Tensor]:
    """``{name: (episodes,)}`` over the first episode of each rollout."""
    rows = [metrics(first_episode(r), config) for r in rollouts]
    return {name: torch.stack([row[name] for row in rows]) for name in rows[0]}


class TaskMetricsLogger(Callback):
    """Logs a task's episode metrics at every evaluation (see the module docstring)."""

    def __init__(self, metrics: EpisodeMetrics):
        super().__init__()
        self.metrics = metrics

    def on_evaluation_end(self, rollouts: List[TensorDictBase]):
        if not rollouts:
            return
        experiment = self.experiment
        table = episode_table(rollouts, self.metrics, experiment.task.config)
        experiment.logger.log(
            {f"eval/agents/{name}": values.mean().item() for name, values in table.items()},
            step=experiment.n_iters_performed,
        )
        writer = experiment.logger.json_writer
        if writer is not None:  # merges into the step BenchMARL's log_evaluation just wrote
            writer.write(
                metrics=table,
                total_frames=experiment.total_frames,
                evaluation_step=experiment.total_frames // experiment.config.evaluation_interval,
            )
