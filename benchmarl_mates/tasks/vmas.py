"""VMAS Discovery with the agent lidar on (31 features), as in the paper.

BenchMARL's ``vmas/discovery`` config has no ``use_agent_lidar`` field (and its type check
rejects one), so this is a task of its own: ``task=vmas/discovery_lidar``.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Callable, Optional

from torchrl.envs import EnvBase

from benchmarl.environments import VmasTask
from benchmarl.environments.vmas.common import VmasClass
from benchmarl.utils import DEVICE_TYPING

from benchmarl_mates.tasks.common import PackageTask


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
