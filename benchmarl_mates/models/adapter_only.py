"""Adapter-only (ablation): the adapter's architecture alone as policy and critic, trained
from scratch, no backbone (RQ3: is the compact adapter enough without the solo policy?).

The adapter maps an observation to the solo network's input format; with no solo network
behind it, its last layer has to produce what the solo network would have: the action
distribution's parameters (actor) or the value (critic).

- Flat observations (VMAS): ``Linear(d, 64) -> Tanh -> Linear(64, out)``: MATES' MLP
  adapter with its output layer sized to the actions (``2 x action_dim``: loc and scale)
  or to the value (1), as a parameter-shared multi-agent MLP.
- Images (POGEMA): MATES' two-conv adapter ``Conv2d(C, 32, 3, p1) -> ReLU -> Conv2d(32, C,
  3, p1)``, flattened, and the smallest head that maps it to actions/value: one
  ``Linear(C*H*W, out)``. As MATES' POGEMA adapter, the convolutions are shared by actor
  and critic (:meth:`AdapterOnly.shared_module_names`), each with its own head.

Trainable and total counts are printed at set-up like every method's.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Dict, List, Optional, Sequence, Type

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.modules import MultiAgentMLP

from benchmarl.models.common import Model

from benchmarl_mates.models.adapter import ConvObservationAdapter
from benchmarl_mates.models.package_config import PackageModelConfig
from benchmarl_mates.models.roles import ADAPTER, HEAD, RoleModel
from benchmarl_mates.option_checks import check_option, check_options


def _is_image(input_spec, in_keys) -> bool:
    return any(len(input_spec[key].shape) == 4 for key in in_keys)


class AdapterOnly(RoleModel, Model):
    """The adapter architecture mapping observations straight to the output.

    Args:
        adapter_num_cells (list of int): hidden widths for flat observations (``[64]``).
        adapter_activation_class (type): their activation (``torch.nn.Tanh``).
        adapter_channels (int): hidden channels for images (32).
    """

    def __init__(
        self,
        adapter_num_cells: Sequence[int],
        adapter_activation_class: Type[nn.Module],
        adapter_channels: int,
        lr: Optional[float] = None,  # the optimizer's, read by MATES' algorithms from the config
        **kwargs,
    ):
        super().__init__(**kwargs)
        out = self.output_leaf_spec.shape[-1]
        self.image = _is_image(self.input_spec, self.in_keys)
        if self.image:
            channels, height, width = self.input_spec[self.in_keys[0]].shape[-3:]
            self.adapter = ConvObservationAdapter(
                channels, adapter_channels, init="plain", device=self.device
            )
            self.head = nn.Linear(channels * height * width, out, device=self.device)
        else:
            self.adapter = MultiAgentMLP(
                n_agent_inputs=sum(self.input_spec[key].shape[-1] for key in self.in_keys),
                n_agent_outputs=out,
                n_agents=self.n_agents,
                centralised=False,
                share_params=self.share_params,
                num_cells=list(adapter_num_cells),
                activation_class=adapter_activation_class,
                device=self.device,
            )

    def _perform_checks(self):
        super()._perform_checks()
        if not self.input_has_agent_dim or self.centralised:
            raise ValueError(
                "AdapterOnly is a decentralised per-agent network (IPPO/ISAC); got "
                f"input_has_agent_dim={self.input_has_agent_dim}, centralised="
                f"{self.centralised}: use model@critic_model=layers/mlp for centralised critics."
            )
        if _is_image(self.input_spec, self.in_keys) and (len(self.in_keys) != 1 or not self.share_params):
            raise ValueError(
                "AdapterOnly on images reads one observation (n_agents, C, H, W) with "
                f"parameters shared by the agents; got {self.input_spec}, "
                f"share_params={self.share_params}."
            )

    def shared_module_names(self) -> List[str]:
        """Images: the convolutions are the actor's and the critic's."""
        return ["adapter"] if self.image else []

    def parameter_roles(self) -> Dict[str, str]:
        roles = {f"adapter.{name}": ADAPTER for name, _ in self.adapter.named_parameters()}
        if self.image:
            roles.update({f"head.{name}": HEAD for name, _ in self.head.named_parameters()})
        return roles

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.image:
            image = tensordict.get(self.in_keys[0])
            out = self.head(self.adapter(image).flatten(-3))
        else:
            out = self.adapter(torch.cat([tensordict.get(k) for k in self.in_keys], dim=-1))
        tensordict.set(self.out_key, out)
        return tensordict


@dataclass
class AdapterOnlyConfig(PackageModelConfig):
    """Config of :class:`AdapterOnly`; yaml: ``conf/model/layers/adapter_only.yaml``."""

    registry_name = "adapter_only"
    adapter_num_cells: Sequence[int] = MISSING
    adapter_activation_class: Type[nn.Module] = MISSING
    adapter_channels: int = MISSING
    #: learning rate of the network (read by MATES' algorithms); ``None``: ``experiment.lr``
    lr: Optional[float] = MISSING

    def __post_init__(self):
        check_option("model.lr", self.lr, "positive", optional=True)
        check_options("model", vars(self), {"adapter_num_cells": "widths", "adapter_channels": "count"},
                      examples={"adapter_num_cells": "[64]", "adapter_channels": 32})

    @staticmethod
    def associated_class():
        return AdapterOnly
