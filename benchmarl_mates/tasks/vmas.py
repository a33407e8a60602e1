"""The VMAS tasks of the paper: their single-agent counterparts and solo network, and
Discovery with the agent lidar on (31 features).

BenchMARL's ``vmas/discovery`` config has no ``use_agent_lidar`` field (and its type check
rejects one), so Discovery as in the paper is a task of its own: ``task=vmas/discovery_lidar``.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Callable, Dict, Optional, Tuple

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from benchmarl.environments import VmasTask
from benchmarl.environments.vmas.common import VmasClass
from benchmarl.models import MlpConfig
from benchmarl.utils import DEVICE_TYPING

from benchmarl_mates.tasks.common import PackageTask
from benchmarl_mates.tasks.metrics import contacts
from benchmarl_mates.tasks.profile import FeatureView, TaskProfile

#: VMAS counts a collision when two agents' surfaces are closer than this (both scenarios'
#: ``min_collision_distance``); Discovery's agents have the fixed radius 0.05.
CONTACT_GAP = 0.005
DISCOVERY_AGENT_RADIUS = 0.05


def _collisions(episode: TensorDictBase, radius: float) -> torch.Tensor:
    """Agent-agent collisions (pairs x steps) from the positions (observation[..., :2])."""
    positions = episode["next", "agents", "observation"][..., :2]
    return contacts(positions, 2 * radius + CONTACT_GAP)


def navigation_episode(episode: TensorDictBase, config: Dict[str, Any]) -> Dict[str, torch.Tensor]:
    """The paper's metric, ``steps_to_complete``: steps until every agent is on its goal, which
    ends the episode (``max_steps`` when it never happens); ``completion`` (1 if it did);
    ``collisions`` per episode (beyond the paper: steps alone reward a collision-blind policy).
    An episode that would complete exactly on its last step counts as not completed (VMAS
    sets the same flag at ``max_steps``)."""
    steps = episode.batch_size[0]
    done = episode["next", "done"][-1].any()
    completed = done & (steps < config["max_steps"])
    return {
        "steps_to_complete": torch.where(completed, steps, config["max_steps"]).float(),
        "completion": completed.float(),
        "collisions": _collisions(episode, config.get("agent_radius", 0.1)),
    }


def discovery_episode(episode: TensorDictBase, config: Dict[str, Any]) -> Dict[str, torch.Tensor]:
    """The paper's metric, ``targets_covered`` in the episode (covered targets respawn), and
    ``collisions`` per episode."""
    covered = episode["next", "agents", "info", "targets_covered"][:, 0]  # the same for all agents
    return {
        "targets_covered": covered.float().sum(),
        "collisions": _collisions(episode, DISCOVERY_AGENT_RADIUS),
    }


class VmasDiscoveryLidarClass(VmasClass):
    """VMAS' ``discovery`` scenario; only the scenario name differs from the task name
    (BenchMARL's VmasClass uses the task name as the scenario)."""

    def get_env_fun(
        self,
        num_envs: int,
        continuous_actions: bool,
        seed: Optional[int],
        device: DEVICE_TYPING,
    ) -> Callable[[], EnvBase]:
        return VmasTask.DISCOVERY.get_task(self.config).get_env_fun(
            num_envs, continuous_actions, seed, device
        )


class MatesVmasTask(PackageTask):
    """Tasks this package adds to BenchMARL's ``vmas`` environment."""

    DISCOVERY_LIDAR = None

    @staticmethod
    def associated_class():
        return VmasDiscoveryLidarClass


def benchmarl_mlp() -> Dict[str, Any]:
    """BenchMARL's ``layers/mlp`` (MLP [256, 256], Tanh): the paper's VMAS solo network."""
    return {"name": "mlp", **MlpConfig._load_from_yaml("mlp")}


def navigation_counterpart(config: Dict[str, Any]) -> Dict[str, Any]:
    """Same 18 features (position, velocity, relative goal, 12 agent-lidar rays that read
    nothing when alone); one agent, its own goal."""
    if config.get("observe_all_goals"):
        raise ValueError(
            "vmas/navigation with observe_all_goals=True observes every agent's goal, so "
            "its observation grows with the team and has no single-agent counterpart of "
            "the same format: set task.observe_all_goals=False."
        )
    return {**config, "n_agents": 1, "agents_with_same_goal": 1, "split_goals": False}


def discovery_counterpart(config: Dict[str, Any]) -> Dict[str, Any]:
    """One agent can only ever cover a target alone: ``agents_per_target=1``."""
    return {**config, "n_agents": 1, "agents_per_target": 1}


def _trailing(shape: Tuple[int, ...], start: int) -> torch.Tensor:
    mask = torch.zeros(shape, dtype=torch.bool)
    mask[start:] = True
    return mask


def navigation_neighbours(config: Dict[str, Any], shape: Tuple[int, ...]) -> torch.Tensor:
    """N_i: the agent lidar, every feature after position, velocity and relative goal
    (none with ``collisions=False``)."""
    return _trailing(shape, 6)


def discovery_neighbours(config: Dict[str, Any], shape: Tuple[int, ...]) -> torch.Tensor:
    """N_i: the agent lidar after position, velocity and the target lidar (none with
    ``use_agent_lidar=False``)."""
    return _trailing(shape, 4 + config["n_lidar_rays_entities"])


def _groups(shape: Tuple[int, ...], **slices: slice) -> Dict[str, torch.Tensor]:
    masks = {}
    for name, where in slices.items():
        masks[name] = torch.zeros(shape, dtype=torch.bool)
        masks[name][where] = True
    return masks


def navigation_groups(config: Dict[str, Any], shape: Tuple[int, ...]) -> Dict[str, torch.Tensor]:
    """Own position and velocity, the relative goal, N_i (the agent lidar)."""
    return _groups(shape, **{"own state": slice(0, 4), "goal": slice(4, 6), "N_i": slice(6, None)})


def navigation_distance(config: Dict[str, Any], observation: torch.Tensor) -> torch.Tensor:
    """Navigation's agent lidar reads ``lidar_range - distance`` (0: nothing in range)."""
    hit = observation[..., 6:].amax(-1)
    return torch.where(hit > 0, config["lidar_range"] - hit, torch.full_like(hit, float("inf")))


def discovery_groups(config: Dict[str, Any], shape: Tuple[int, ...]) -> Dict[str, torch.Tensor]:
    """Own position and velocity, the target lidar, N_i (the agent lidar)."""
    targets = 4 + config["n_lidar_rays_entities"]
    return _groups(shape, **{"own state": slice(0, 4), "targets": slice(4, targets), "N_i": slice(targets, None)})


def discovery_distance(config: Dict[str, Any], observation: torch.Tensor) -> torch.Tensor:
    """Discovery's agent lidar reads the distance (``lidar_range``: nothing in range)."""
    nearest = observation[..., 4 + config["n_lidar_rays_entities"]:].amin(-1)
    return torch.where(nearest < config["lidar_range"] - 1e-6, nearest, torch.full_like(nearest, float("inf")))


def check_navigation(config: Dict[str, Any]) -> None:
    """Goal sharing as VMAS' navigation scenario asserts it."""
    if not 1 <= config["agents_with_same_goal"] <= config["n_agents"]:
        raise ValueError(
            f"task.agents_with_same_goal={config['agents_with_same_goal']} must lie between 1 "
            f"and task.n_agents={config['n_agents']}: set it to 1 (one goal per agent)."
        )


def check_discovery(config: Dict[str, Any]) -> None:
    """Targets a team of this size can cover."""
    if config["agents_per_target"] > config["n_agents"]:
        raise ValueError(
            f"task.agents_per_target={config['agents_per_target']} is more than task.n_agents="
            f"{config['n_agents']}: no target could ever be covered; set it to at most the team size "
            "(this package's default: 1)."
        )


#: the task fields of BenchMARL's Navigation, checked as task.<field> (option_checks.RULES)
NAVIGATION_FIELDS = {
    "max_steps": "count", "n_agents": "count", "collisions": "bool", "agents_with_same_goal": "count",
    "split_goals": "bool", "observe_all_goals": "bool", "shared_rew": "bool", "lidar_range": "positive",
    "agent_radius": "positive", "n_lidar_rays": "count",
}
DISCOVERY_FIELDS = {
    "max_steps": "count", "n_agents": "count", "n_targets": "count", "lidar_range": "positive",
    "covering_range": "positive", "agents_per_target": "count", "targets_respawn": "bool", "shared_reward": "bool",
    "use_agent_lidar": "bool", "n_lidar_rays_entities": "count", "n_lidar_rays_agents": "count",
}


NAVIGATION_PROFILE = TaskProfile(
    counterpart=navigation_counterpart,
    solo_network=benchmarl_mlp,
    episode_metrics=navigation_episode,
    headline="steps_to_complete",
    lower_is_better=("steps_to_complete", "collisions"),
    fields=NAVIGATION_FIELDS,
    check_config=check_navigation,
    neighbours=navigation_neighbours,
    # the observation holds position minus goal (VMAS' navigation.py), so the goal lies along its negative
    inspection=FeatureView(navigation_groups, navigation_distance, goal=lambda observation: -observation[..., 4:6]),
)
DISCOVERY_LIDAR_PROFILE = TaskProfile(
    counterpart=discovery_counterpart,
    solo_network=benchmarl_mlp,
    episode_metrics=discovery_episode,
    headline="targets_covered",
    lower_is_better=("collisions",),
    fields=DISCOVERY_FIELDS,
    check_config=check_discovery,
    neighbours=discovery_neighbours,
    inspection=FeatureView(discovery_groups, discovery_distance),
)
DISCOVERY_HINT = (
    "BenchMARL's vmas/discovery has the agent lidar off (19 features), so N_i is empty "
    "and MATES has nothing to adapt to; use task=vmas/discovery_lidar (31 features, "
    "as in the paper)."
)


@dataclass
class DiscoveryLidarTaskConfig:
    """Schema of ``conf/task/vmas/discovery_lidar.yaml``."""

    max_steps: int = MISSING
    n_agents: int = MISSING
    n_targets: int = MISSING
    lidar_range: float = MISSING
    covering_range: float = MISSING
    agents_per_target: int = MISSING
    targets_respawn: bool = MISSING
    shared_reward: bool = MISSING
    use_agent_lidar: bool = MISSING
    n_lidar_rays_entities: int = MISSING
    n_lidar_rays_agents: int = MISSING
