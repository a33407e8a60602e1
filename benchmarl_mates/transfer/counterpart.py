"""Single-agent counterparts: the multi-agent task's scenario with one agent and the same
observation format, so that the solo policy's input is what the adapter must produce."""
from __future__ import annotations

from typing import Any, Callable, Dict


def _navigation(config: Dict[str, Any]) -> Dict[str, Any]:
    if config.get("observe_all_goals"):
        raise ValueError(
            "vmas/navigation with observe_all_goals=True observes every agent's goal, so "
            "its observation grows with the team and has no single-agent counterpart of "
            "the same format: set task.observe_all_goals=False."
        )
    # Same 18 features (position, velocity, relative goal, 12 agent-lidar rays that read
    # nothing when alone); one agent, its own goal.
    return {**config, "n_agents": 1, "agents_with_same_goal": 1, "split_goals": False}


def _discovery(config: Dict[str, Any]) -> Dict[str, Any]:
    # One agent can only ever cover a target alone: agents_per_target=1.
    return {**config, "n_agents": 1, "agents_per_target": 1}


def _pogema(config: Dict[str, Any]) -> Dict[str, Any]:
    # Same maps and observation format; channel 1 then shows only the agent itself.
    return {**config, "num_agents": 1}


COUNTERPARTS: Dict[str, Callable[[Dict[str, Any]], Dict[str, Any]]] = {
    "vmas/navigation": _navigation,
    "vmas/discovery_lidar": _discovery,
    "pogema/lifelong": _pogema,
}

_HINTS = {
    "vmas/discovery": (
        "BenchMARL's vmas/discovery has the agent lidar off (19 features), so N_i is empty "
        "and MATES has nothing to adapt to; use task=vmas/discovery_lidar (31 features, "
        "as in the paper)."
    ),
}


def single_agent_counterpart(task_name: str, config: Dict[str, Any]) -> Dict[str, Any]:
    """The counterpart's task config for ``task_name`` ("env/task") configured by ``config``."""
    if task_name in COUNTERPARTS:
        return COUNTERPARTS[task_name](dict(config))
    hint = _HINTS.get(task_name, "")
    raise ValueError(
        f"Task '{task_name}' has no single-agent counterpart in benchmarl_mates "
        f"(known: {sorted(COUNTERPARTS)}). {hint} Otherwise train a solo policy on your "
        "own single-agent version and pass its checkpoint as solo.checkpoint=<path>."
    )
