"""``task=pogema/lifelong``: the batched POGEMA env as a BenchMARL task, and its profile.

Throughput (goals reached per step, all agents together) is the paper's metric: logged in
BenchMARL's evaluation logs as ``eval/agents/throughput`` by the profile's
``TaskMetricsLogger`` (attached by this package's algorithms and reproduce jobs).
The single-agent counterpart is the same maps with one agent; the solo network is the
Follower ResNet (``conf/model/layers/pogema_resnet.yaml``).
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Callable, Dict, List, Optional

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite
from torchrl.envs import EnvBase

from benchmarl.environments.common import TaskClass
from benchmarl.utils import _read_yaml_config, DEVICE_TYPING

from benchmarl_mates.conf_dir import CONF_DIR
from benchmarl_mates.tasks.common import PackageTask
from benchmarl_mates.tasks.pogema.env import PogemaLifelongEnv, REWARDS
from benchmarl_mates.tasks.profile import FeatureView, TaskProfile


def throughput(rollout: TensorDictBase) -> torch.Tensor:
    """Goals reached per step, summed over agents: ``(*batch, steps, N)`` -> ``(*batch,)``."""
    reached = rollout["next", "agents", "info", "goal_reached"].float()
    return reached.sum(-1).mean(-1)


def throughput_episode(episode: TensorDictBase, config: Dict[str, Any]) -> Dict[str, torch.Tensor]:
    """The paper's metric of one evaluation episode: ``throughput``."""
    return {"throughput": throughput(episode)}


class PogemaClass(TaskClass):
    """Lifelong POGEMA, one agent group, 5 discrete actions, per-agent rewards."""

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: Optional[int], device: DEVICE_TYPING
    ) -> Callable[[], EnvBase]:
        config = dict(self.config)
        task_seed = config.pop("seed")
        seed = task_seed if seed is None else seed
        return lambda: PogemaLifelongEnv(num_envs=num_envs, seed=seed, device=device, **config)

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return self.config["episode_length"]

    def group_map(self, env: EnvBase) -> Dict[str, List[str]]:
        return {"agents": [f"agent_{i}" for i in range(self.config["num_agents"])]}

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec_unbatched.clone()
        del spec["agents", "info"]
        return spec

    def info_spec(self, env: EnvBase) -> Optional[Composite]:
        spec = env.full_observation_spec_unbatched.clone()
        del spec["agents", "observation"]
        return spec

    def state_spec(self, env: EnvBase) -> Optional[Composite]:
        return None

    def action_mask_spec(self, env: EnvBase) -> Optional[Composite]:
        return None

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec_unbatched

    @staticmethod
    def log_info(batch: TensorDictBase) -> Dict[str, float]:
        return {"collection/agents/throughput": throughput(batch).mean().item()}

    @staticmethod
    def env_name() -> str:
        return "pogema"


class PogemaTask(PackageTask):
    """POGEMA tasks of this package."""

    LIFELONG = None

    @staticmethod
    def associated_class():
        return PogemaClass


def follower_resnet() -> Dict[str, Any]:
    """The Follower ResNet's model config dict (``model=layers/pogema_resnet``)."""
    return _read_yaml_config(str(CONF_DIR / "model" / "layers" / "pogema_resnet.yaml"))


def lifelong_counterpart(config: Dict[str, Any]) -> Dict[str, Any]:
    """Same maps and observation format; channel 1 then shows only the agent itself."""
    return {**config, "num_agents": 1}


def lifelong_groups(config: Dict[str, Any], shape) -> Dict[str, torch.Tensor]:
    """Channel 0 (obstacles and the path to the goal: o_i) and channel 1 (the agents: N_i)."""
    path, agents = torch.zeros(shape, dtype=torch.bool), torch.zeros(shape, dtype=torch.bool)
    path[0], agents[1] = True, True
    return {"obstacles and path": path, "N_i": agents}


def lifelong_distance(config: Dict[str, Any], observation: torch.Tensor) -> torch.Tensor:
    """The nearest other agent in the window, in cells (Chebyshev), from channel 1."""
    agents = observation[..., 1, :, :] != 0
    size = agents.shape[-1]
    centre = size // 2
    rows = torch.arange(size, device=observation.device)
    cells = torch.maximum((rows[:, None] - centre).abs(), (rows[None, :] - centre).abs()).float()
    cells[centre, centre] = float("inf")  # the agent itself
    return torch.where(agents, cells, torch.full_like(cells, float("inf"))).flatten(-2).amin(-1)


#: the task fields of task=pogema/lifelong, checked as task.<field> (option_checks.RULES)
LIFELONG_FIELDS = {
    "num_agents": "count", "size": "count", "density": "fraction", "map_name": "text", "num_maps": "count",
    "obs_radius": "count", "episode_length": "count", "collision_system": ("soft", "priority", "block_both"),
    "reward": REWARDS, "path_reward": "nonnegative", "seed": "seed",
}
#: the paper's observation window (obs_radius 5)
PAPER_WINDOW = 11


def check_lifelong(config: Dict[str, Any]) -> None:
    """A ``map_name`` pogema does not hold is refused (pogema would draw a random map without a
    word); one line on a window wider than the map: valid, but every observation grows with it."""
    from pogema.grid_registry import in_registry

    name = config.get("map_name")
    if name is not None and not in_registry(name):
        raise ValueError(
            f"task.map_name={name}: pogema's grid registry holds no map of that name, so pogema would draw a random "
            f"map instead, without a word: register it first (pogema.grid_registry.RegisteredGrid(name=..., "
            "grid_str=...)), or leave task.map_name unset for a random task.size x task.size map of task.density.")
    window = 2 * config["obs_radius"] + 1
    if config.get("map_name") is None and window > config["size"]:
        print(
            f"[benchmarl-mates] task.obs_radius={config['obs_radius']}: a {window} x {window} window on a "
            f"{config['size']} x {config['size']} map sees no more than the map, yet makes every observation "
            f"2 x {window} x {window}, {window ** 2 / PAPER_WINDOW ** 2:.1f}x the cells of the paper's "
            f"{PAPER_WINDOW} x {PAPER_WINDOW}, and the ResNet's cost with it; task.obs_radius="
            f"{(config['size'] - 1) // 2} is the widest window within the map.",
            flush=True,
        )


def lifelong_neighbours(config: Dict[str, Any], shape) -> torch.Tensor:
    """N_i: channel 1, the agents (with the agent itself at the centre)."""
    mask = torch.zeros(shape, dtype=torch.bool)
    mask[1] = True
    return mask


LIFELONG_PROFILE = TaskProfile(
    counterpart=lifelong_counterpart,
    solo_network=follower_resnet,
    episode_metrics=throughput_episode,
    headline="throughput",
    team_key="num_agents",
    eval_team_sizes=(16, 32, 64, 128, 192),
    fields=LIFELONG_FIELDS,
    optional_fields=("map_name",),
    check_config=check_lifelong,
    neighbours=lifelong_neighbours,
    inspection=FeatureView(lifelong_groups, lifelong_distance),
    refused_algorithms={
        name: f"{name}'s centralised critic is BenchMARL's MLP, trained from scratch, which reads flat "
              "observations, and POGEMA's are images (channels x window x window)"
        for name in ("mappo", "masac")
    } | {
        "isac": "the POGEMA solo network is the Follower ResNet, an actor and a state-value head on one "
                "encoder, and SAC's critic is Q-networks of (observation, action), which no solo run here trains",
    },
)


@dataclass
class PogemaLifelongTaskConfig:
    """Schema of ``conf/task/pogema/lifelong.yaml``."""

    num_agents: int = MISSING
    size: int = MISSING
    density: float = MISSING
    map_name: Optional[str] = MISSING
    num_maps: int = MISSING
    obs_radius: int = MISSING
    episode_length: int = MISSING
    collision_system: str = MISSING
    reward: str = MISSING
    path_reward: float = MISSING
    seed: int = MISSING
