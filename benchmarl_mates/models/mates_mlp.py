"""MatesMlp: MATES for flat feature observations (VMAS), adapter ``d -> 64 -> d``."""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Sequence, Type

from torch import nn

from benchmarl_mates.models.adapter import ObservationAdapter
from benchmarl_mates.models.mates import Mates, MatesFields


class MatesMlp(Mates):
    """An :class:`ObservationAdapter` MLP in front of a frozen solo network.

    Inputs: ``(*batch, n_agents, f_k)`` flat features, concatenated to ``d = sum f_k``.

    Args:
        adapter_num_cells (list of int): hidden widths of the adapter (``[64]`` in the paper).
        adapter_activation_class (type): adapter activation (``torch.nn.Tanh`` in the paper).
        **kwargs: see :class:`~benchmarl_mates.models.mates.Mates`.
    """

    def __init__(
        self,
        adapter_num_cells: Sequence[int],
        adapter_activation_class: Type[nn.Module],
        **kwargs,
    ):
        self.adapter_num_cells = list(adapter_num_cells)
        self.adapter_activation_class = adapter_activation_class
        super().__init__(**kwargs)

    def new_adapter(self) -> nn.Module:
        return ObservationAdapter(
            n_features=sum(self.feature_sizes),
            n_agents=self.n_agents,
            share_params=self.share_params,
            num_cells=self.adapter_num_cells,
            activation_class=self.adapter_activation_class,
            init=self.adapter_init,
            device=self.device,
            input_norm=self.adapter_input_norm,
            residual_view=self.residual_view,
        )

    def _perform_checks(self):
        super()._perform_checks()
        for key in self.in_keys:
            shape = self.input_spec[key].shape
            if len(shape) != 2 or shape[0] != self.n_agents:
                raise ValueError(
                    f"MatesMlp maps flat per-agent feature vectors of shape (n_agents, d); "
                    f"input {key} has shape {tuple(shape)}. Image observations need "
                    "MatesCnn (model=layers/mates_cnn, or model=mates, which picks it); other "
                    "layouts need flattening in the task."
                )


@dataclass
class MatesMlpConfig(MatesFields):
    """Config of :class:`MatesMlp`; yaml: ``conf/model/layers/mates_mlp.yaml``."""

    registry_name = "mates_mlp"
    adapter_num_cells: Sequence[int] = MISSING
    adapter_activation_class: Type[nn.Module] = MISSING

    @staticmethod
    def associated_class():
        return MatesMlp
