"""What MATES needs to know about a task, kept with the task: its single-agent counterpart,
its default solo network, its team-size field and the paper's metrics of it.

Each task module defines its :class:`TaskProfile`; ``tasks/registry.py`` gathers them by
BenchMARL task name ("env/task"), and algorithms ask it (``profile_of``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, Optional, Tuple

import torch

from benchmarl.environments.common import TaskClass
from benchmarl.experiment.callback import Callback

from benchmarl_mates.tasks.metrics import EpisodeMetrics, TaskMetricsLogger


@dataclass(frozen=True)
class FeatureView:
    """How the adapter inspection (``benchmarl_mates.inspection``) reads a task's observation.

    Args:
        groups: (task config, per-agent observation shape) -> ``{name: bool mask of that
            shape}``, the observation's feature groups (e.g. own state, goal, N_i).
        neighbour_distance: (task config, observations ``(..., *shape)``) -> ``(...)``: the
            nearest other agent's distance as the agent's N_i shows it (``inf``: none in view).
        goal: observations ``(..., *shape)`` -> ``(..., action_dim)``, the direction the solo
            task pulls the agent (Navigation: towards its goal); ``None`` where there is none.
    """

    groups: Callable[[Dict[str, Any], Tuple[int, ...]], Dict[str, torch.Tensor]]
    neighbour_distance: Callable[[Dict[str, Any], torch.Tensor], torch.Tensor]
    goal: Optional[Callable[[torch.Tensor], torch.Tensor]] = None


@dataclass(frozen=True)
class TaskProfile:
    """A task's knowledge for MATES.

    Args:
        counterpart: multi-agent task config -> its single-agent counterpart's config
            (same observation format, one agent); raises where no counterpart exists.
        solo_network: the model config dict (with ``name``) of the task's solo network.
        episode_metrics: one evaluation episode -> the paper's metrics of it
            (``tasks/metrics.py``).
        headline: the name of the paper's metric among them (the one its figures plot).
        lower_is_better: the names among them where a lower value is better (Navigation's
            steps and collisions); every other metric is higher-is-better.
        team_key: the task config field that holds the team size.
        eval_team_sizes: the team sizes of the paper's team-size figures.
        fields: ``{field: rule}`` of the task config (rules of ``option_checks.RULES``, or
            a tuple of the allowed values), each checked as ``task.<field>`` before the env
            is built, after the team size check that every task gets (``require_team``).
        optional_fields: those of ``fields`` that may be ``null``.
        check_config: raises, naming the fields and a valid value, on what ``fields`` cannot
            say (one field against another); may print one line on a valid config whose
            cost is far beyond the paper's.
        neighbours: (task config, per-agent observation shape) -> a bool tensor of that
            shape, True where the observation holds N_i (what the multi-agent task adds
            about other agents); ``None``: the task does not say, so no solo view.
        inspection: how the adapter inspection reads the observation (:class:`FeatureView`);
            ``None``: the task cannot be inspected.
        refused_algorithms: ``{BenchMARL algorithm name: why MATES cannot run under it on
            this task}``, refused before anything trains (an algorithm whose action space
            the task lacks is refused for every task).
    """

    counterpart: Callable[[Dict[str, Any]], Dict[str, Any]]
    solo_network: Callable[[], Dict[str, Any]]
    episode_metrics: EpisodeMetrics
    headline: str
    lower_is_better: Tuple[str, ...] = ()
    team_key: str = "n_agents"
    eval_team_sizes: Tuple[int, ...] = (2, 4, 8, 12, 16)
    fields: Mapping[str, Any] = field(default_factory=dict)
    optional_fields: Tuple[str, ...] = ()
    check_config: Callable[[Dict[str, Any]], None] = field(default=lambda config: None)
    neighbours: Optional[Callable[[Dict[str, Any], Tuple[int, ...]], torch.Tensor]] = None
    inspection: Optional[FeatureView] = None
    refused_algorithms: Mapping[str, str] = field(default_factory=dict)

    def callbacks(self) -> List[Callback]:
        """The experiment callbacks that log the task's metrics at every evaluation."""
        return [TaskMetricsLogger(self.episode_metrics)]


def require_team(config: Dict[str, Any], key: str, task: str) -> None:
    """At least one agent in ``config[key]``; the error names ``task.<key>``."""
    if config[key] < 1:
        raise ValueError(
            f"task.{key}={config[key]}: {task} needs at least one agent; set task.{key} "
            "to 1 or more (the paper uses 2-16 on VMAS, 16-192 on POGEMA)."
        )


def task_name(task: TaskClass) -> str:
    """BenchMARL's registry name ("env/task") of a built task."""
    return f"{task.env_name()}/{task.name.lower()}"



def acts_continuous(task: TaskClass, algorithm_config, prefer_continuous: bool) -> bool:
    """The action type a run of ``algorithm_config`` on the built ``task`` acts in, by
    BenchMARL's rule (``Experiment._set_action_type``): ``prefer_continuous_actions`` decides
    only where both have both types."""
    continuous = task.supports_continuous_actions() and algorithm_config.supports_continuous_actions()
    discrete = task.supports_discrete_actions() and algorithm_config.supports_discrete_actions()
    if continuous and discrete:
        return bool(prefer_continuous)
    return continuous or (not discrete and bool(prefer_continuous))
