"""ObservationAdapter: the trainable C_phi of MATES for flat feature observations.

Shapes: ``(*batch, n_agents, d) -> (*batch, n_agents, d)``. Everything in it trains.
"""
from __future__ import annotations

from typing import Optional, Sequence, Type

import torch
from torch import nn
from torchrl.modules import MLP, MultiAgentMLP

from benchmarl_mates.models.solo_network import head_parameter_names

#: ``plain`` is the paper's adapter; ``identity`` is residual, ``x + MLP(x)``, with the
#: last layer zeroed so that C_phi is the identity (MATES policy == solo policy) at start;
#: ``solo_view`` is residual on the solo view, ``SoloView(x) + MLP(x)``, last layer zeroed:
#: at start N_i reads as the counterpart shows it (MATES policy == the paper's Solo).
ADAPTER_INITS = ("plain", "identity", "solo_view")
#: ``none``: C_phi reads its input as it is; ``layer``: each sample's input is standardised
#: over its features first (flat: LayerNorm over d; images: over C, H, W), with no
#: parameters, so the counts of Table I are unchanged. The residual adds the raw input.
ADAPTER_INPUT_NORMS = ("none", "layer")


def _check_choices(init: str, input_norm: str, residual_view: Optional[nn.Module]) -> None:
    if init not in ADAPTER_INITS:
        raise ValueError(f"adapter_init must be one of {ADAPTER_INITS}, got '{init}'")
    if input_norm not in ADAPTER_INPUT_NORMS:
        raise ValueError(f"adapter_input_norm must be one of {ADAPTER_INPUT_NORMS}, got '{input_norm}'")
    if (init == "solo_view") != (residual_view is not None):
        raise ValueError("adapter_init=solo_view takes a residual_view (SoloView), and only it does")


class ResidualAdapter(nn.Module):
    """What the adapters share: ``out = residual(x) + net(norm(x))`` (``identity``: the
    residual is ``x``; ``solo_view``: the solo view of ``x``), or ``net(norm(x))`` (``plain``)."""

    def _set_residual(self, init: str, residual_view: Optional[nn.Module]) -> None:
        self.residual = init != "plain"
        self.residual_view = residual_view if residual_view is not None else nn.Identity()

    def _adapt(self, observation: torch.Tensor, adapted: torch.Tensor) -> torch.Tensor:
        return self.residual_view(observation) + adapted if self.residual else adapted


class ObservationAdapter(ResidualAdapter):
    """``Linear(d, h) -> act -> ... -> Linear(h, d)``, one set of weights shared by the agents
    (or one per agent when ``share_params`` is False)."""

    def __init__(
        self,
        n_features: int,
        n_agents: int,
        share_params: bool,
        num_cells: Sequence[int],
        activation_class: Type[nn.Module],
        init: str,
        device,
        input_norm: str = "none",
        residual_view: Optional[nn.Module] = None,
    ):
        super().__init__()
        _check_choices(init, input_norm, residual_view)
        self._set_residual(init, residual_view)
        self.input_norm = (
            nn.LayerNorm(n_features, elementwise_affine=False, device=device)
            if input_norm == "layer"
            else nn.Identity()
        )
        layers = dict(num_cells=list(num_cells), activation_class=activation_class, device=device)
        # One shared MLP is applied to every agent directly (MultiAgentMLP's functional
        # call per forward costs as much as the adapter's arithmetic); per-agent weights
        # need MultiAgentMLP.
        self.mlp = (
            MLP(in_features=n_features, out_features=n_features, **layers)
            if share_params
            else MultiAgentMLP(
                n_agent_inputs=n_features,
                n_agent_outputs=n_features,
                n_agents=n_agents,
                centralised=False,
                share_params=False,
                **layers,
            )
        )
        if self.residual:
            with torch.no_grad():
                for name, param in self.mlp.named_parameters():
                    if name in head_parameter_names(self.mlp):
                        param.zero_()

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        return self._adapt(observation, self.mlp(self.input_norm(observation)))


class ConvObservationAdapter(ResidualAdapter):
    """C_phi for image observations: ``Conv2d(c, h, 3, p1) -> ReLU -> Conv2d(h, c, 3, p1)``,
    one set of weights shared by the agents. Shapes: ``(*batch, C, H, W)`` to the same."""

    def __init__(
        self, n_channels: int, hidden_channels: int, init: str, device, input_norm: str = "none",
        residual_view: Optional[nn.Module] = None,
    ):
        super().__init__()
        _check_choices(init, input_norm, residual_view)
        self._set_residual(init, residual_view)
        self.input_norm = (
            nn.GroupNorm(1, n_channels, affine=False, device=device) if input_norm == "layer" else nn.Identity()
        )
        self.conv = nn.Sequential(
            nn.Conv2d(n_channels, hidden_channels, 3, padding=1, device=device),
            nn.ReLU(),
            nn.Conv2d(hidden_channels, n_channels, 3, padding=1, device=device),
        )
        if self.residual:
            with torch.no_grad():
                self.conv[-1].weight.zero_()
                self.conv[-1].bias.zero_()

    def forward(self, observation: torch.Tensor) -> torch.Tensor:
        image = observation.flatten(0, -4)
        return self._adapt(observation, self.conv(self.input_norm(image)).view(observation.shape))
