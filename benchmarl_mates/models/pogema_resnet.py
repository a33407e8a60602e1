"""The POGEMA backbone after Follower: a 64-channel ResNet encoder with one residual block.

Input ``(*batch, n_agents, 2, 11, 11)``; encoder ``Conv2d(2,64,3,p1)``, residual block
``[ReLU, Conv2d(64,64,3,p1), ReLU, Conv2d(64,64,3,p1)] + skip``, ReLU, flatten (7,744);
then a head ``Linear(7744, out)``: 5 logits for the actor, 1 value for the critic.
Actor and critic share one encoder: MATES' algorithms tie the critic's ``encoder`` to
the actor's (:meth:`PogemaResNet.shared_module_names`), so Classic MARL has 121,542
parameters, not two encoders.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import List

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models.common import Model

from benchmarl_mates.models.package_config import PackageModelConfig
from benchmarl_mates.option_checks import check_options


class ResidualBlock(nn.Module):
    def __init__(self, channels: int, device):
        super().__init__()
        self.body = nn.Sequential(
            nn.ReLU(),
            nn.Conv2d(channels, channels, 3, padding=1, device=device),
            nn.ReLU(),
            nn.Conv2d(channels, channels, 3, padding=1, device=device),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class PogemaResNet(Model):
    """Encoder (shared by actor and critic) and this network's own linear head.

    Args:
        num_channels (int): encoder width (64).
        num_res_blocks (int): residual blocks (1).
    """

    def __init__(self, num_channels: int, num_res_blocks: int, **kwargs):
        super().__init__(**kwargs)
        channels, height, width = self.input_leaf_spec.shape[-3:]
        self.encoder = nn.Sequential(
            nn.Conv2d(channels, num_channels, 3, padding=1, device=self.device),
            *[ResidualBlock(num_channels, self.device) for _ in range(num_res_blocks)],
            nn.ReLU(),
            nn.Flatten(),
        )
        self.head = nn.Linear(
            num_channels * height * width, self.output_leaf_spec.shape[-1], device=self.device
        )

    @staticmethod
    def shared_module_names() -> List[str]:
        """Submodules that actor and critic hold in common."""
        return ["encoder"]

    def _perform_checks(self):
        super()._perform_checks()
        if len(self.in_keys) != 1 or len(self.input_leaf_spec.shape) != 4:
            raise ValueError(
                "PogemaResNet reads one image observation of shape (n_agents, C, H, W), "
                f"got {self.input_spec}"
            )
        if not self.input_has_agent_dim or self.centralised or not self.share_params:
            raise ValueError(
                "PogemaResNet is a decentralised, parameter-shared network (IPPO with "
                "share_policy_params=True and share_param_critic=True)."
            )

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        image = tensordict.get(self.in_key)
        features = self.encoder(image.flatten(0, -4))
        out = self.head(features).unflatten(0, image.shape[:-3])
        tensordict.set(self.out_key, out)
        return tensordict


@dataclass
class PogemaResNetConfig(PackageModelConfig):
    """Config of :class:`PogemaResNet`; yaml: ``conf/model/layers/pogema_resnet.yaml``."""

    registry_name = "pogema_resnet"
    num_channels: int = MISSING
    num_res_blocks: int = MISSING

    def __post_init__(self):
        check_options("model", vars(self), {"num_channels": "count", "num_res_blocks": "frames"},
                      examples={"num_channels": 64, "num_res_blocks": 1})

    @staticmethod
    def associated_class():
        return PogemaResNet
