"""MatesCnn: MATES for image observations (POGEMA), adapter
``Conv2d(2,32,3,p1) -> ReLU -> Conv2d(32,2,3,p1)`` (1,186 parameters) in front of the
frozen solo network. The adapter and the backbone's encoder are shared by actor and
critic (see :meth:`MatesCnn.shared_module_names`)."""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import List

from torch import nn

from benchmarl_mates.models.adapter import ConvObservationAdapter
from benchmarl_mates.models.mates import Mates, MatesFields


class MatesCnn(Mates):
    """A :class:`ConvObservationAdapter` in front of a frozen solo network.

    Args:
        adapter_channels (int): hidden channels of the adapter (32 in the paper).
        **kwargs: see :class:`~benchmarl_mates.models.mates.Mates`.
    """

    def __init__(self, adapter_channels: int, **kwargs):
        self.adapter_channels = adapter_channels
        super().__init__(**kwargs)

    def new_adapter(self) -> nn.Module:
        return ConvObservationAdapter(
            n_channels=self.input_leaf_spec.shape[-3],
            hidden_channels=self.adapter_channels,
            init=self.adapter_init,
            device=self.device,
            input_norm=self.adapter_input_norm,
            residual_view=self.residual_view,
        )

    def shared_module_names(self) -> List[str]:
        """The adapter and what the solo network shares (its encoder)."""
        return ["adapter", *[f"backbone.{name}" for name in self.backbone.shared_module_names()]]

    def _perform_checks(self):
        super()._perform_checks()
        if len(self.in_keys) != 1 or len(self.input_leaf_spec.shape) != 4 or not self.share_params:
            raise ValueError(
                "MatesCnn adapts one image observation of shape (n_agents, C, H, W) with "
                f"one adapter shared by the agents; got {self.input_spec}, "
                f"share_params={self.share_params}."
            )


@dataclass
class MatesCnnConfig(MatesFields):
    """Config of :class:`MatesCnn`; yaml: ``conf/model/layers/mates_cnn.yaml``."""

    registry_name = "mates_cnn"
    adapter_channels: int = MISSING

    @staticmethod
    def associated_class():
        return MatesCnn
