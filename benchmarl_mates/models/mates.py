"""Mates: pi_MATES(a | o) = pi_solo(a | C_phi(o)), the composition behind MatesMlp and MatesCnn.

The model's inputs (each ``(*batch, n_agents, *f_k)``; e.g. the observation, or the
observation and the action of a Q-network) are concatenated on the last dim, mapped by
the trainable adapter ``C_phi`` (built by the subclass) to the same shape, split back
into the same keys and fed to the :class:`FrozenBackbone` (the solo network); a BenchMARL
``Mlp`` solo network, which would concatenate them again, gets the adapted concatenation
directly (``flat_backbone``; the same values and gradients). The caller's tensordict
keeps the raw observation; only the output key is written to it.
Trainable: ``adapter.*`` and, with ``train_head``, the backbone's last layer.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, MISSING
from typing import Any, Dict, Iterator, List, Optional, Tuple

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models.common import Model
from benchmarl.models.mlp import Mlp

from benchmarl_mates.models.adapter import ADAPTER_INITS, ADAPTER_INPUT_NORMS
from benchmarl_mates.models.roles import ADAPTER, RoleModel, SoloBackedConfig
from benchmarl_mates.models.solo_network import FrozenBackbone, SoloNetwork
from benchmarl_mates.models.solo_view import solo_view_for
from benchmarl_mates.option_checks import check_options


class Mates(RoleModel, Model):
    """A trainable adapter in front of a frozen solo network.

    Args:
        backbone (dict): the solo network's model config.
        checkpoint (str): the solo experiment's BenchMARL checkpoint.
        train_head (bool): train the backbone's last layer (MATES critic) or not (MATES-NH).
        adapter_init (str): ``identity`` (residual ``x + C(x)``, zero last layer; the
            default), ``solo_view`` (residual ``SoloView(x) + C(x)``, zero last layer: MATES
            starts as the paper's Solo, N_i unseen) or ``plain`` (the paper's).
        adapter_input_norm (str): ``none`` (the paper's) or ``layer``: the adapter's input
            standardised per sample over its features, with no parameters.
        random_backbone (bool): a frozen randomly initialised backbone instead of the solo
            network (ablation).
        check_finite (bool): stop at the first non-finite input, naming its key and agents.
        q_slot (int, optional): which Q-network of a multi-Q solo critic to load.
        lr (float, optional): learning rate of the trainable tensors (read by MATES'
            algorithms); ``None`` uses ``experiment.lr``.
        solo_view (dict, optional): where N_i is and the counterpart's value of it
            (``models/solo_view.py``), for ``adapter_init=solo_view``.
    """

    def __init__(
        self,
        backbone: Optional[Dict[str, Any]],
        checkpoint: Optional[str],
        train_head: bool,
        adapter_init: str,
        adapter_input_norm: str,
        random_backbone: bool,
        q_slot: Optional[int],
        lr: Optional[float],
        check_finite: bool,
        solo_view: Optional[Dict[str, Any]],
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.adapter_init = adapter_init
        self.adapter_input_norm = adapter_input_norm
        self.check_finite = check_finite
        self.feature_sizes = [self.input_spec[key].shape[-1] for key in self.in_keys]
        if adapter_init == "solo_view" and solo_view is None:
            raise ValueError(
                f"{type(self).__name__} for group '{self.agent_group}': adapter_init=solo_view "
                "needs the task's solo view (where N_i is, and what the single-agent "
                "counterpart shows there), which MATES' algorithms (model=<method> under any algorithm) fill "
                "in for this package's tasks; elsewhere use adapter_init=identity."
            )
        #: the residual path of adapter_init=solo_view (None otherwise)
        self.residual_view = (
            solo_view_for(solo_view, self.in_keys, self.feature_sizes, self.device)
            if adapter_init == "solo_view"
            else None
        )
        self.adapter = self.new_adapter()
        self.backbone = FrozenBackbone(
            backbone=backbone,
            checkpoint=checkpoint,
            train_head=train_head,
            random_backbone=random_backbone,
            q_slot=q_slot,
            lr=lr,
            solo_view=None,  # the adapter's output is the solo network's view
            **kwargs,
        )
        solo = self.backbone.model
        # BenchMARL's Mlp concatenates these same keys, in this order, before its MLP: the
        # adapted concatenation goes straight in, with no split, second concatenation or
        # tensordict round trip (ops that cost about what the adapter's arithmetic does on
        # ISAC's vmapped Q-networks)
        self.flat_backbone = (
            type(solo) is Mlp
            and solo.num_feature_dims == 1
            and solo.output_has_agent_dim
            and list(solo.in_keys) == list(self.in_keys)
        )

    def new_adapter(self) -> nn.Module:
        """A freshly initialised C_phi, mapping the concatenated inputs to their own shape."""
        raise NotImplementedError

    @contextmanager
    def adapter_disabled(self) -> Iterator["Mates"]:
        """This model with ``C_phi`` bypassed (its input goes to the frozen solo network as it
        is): the solo policy, with the same object (as PEFT's ``disable_adapter``)."""
        adapter, self.adapter = self.adapter, nn.Identity()
        try:
            yield self
        finally:
            self.adapter = adapter

    def parameter_roles(self) -> Dict[str, str]:
        roles = {f"adapter.{name}": ADAPTER for name, _ in self.adapter.named_parameters()}
        roles.update(
            {f"backbone.{name}": role for name, role in self.backbone.parameter_roles().items()}
        )
        return roles

    def solo_networks(self) -> List[Tuple[str, SoloNetwork]]:
        return [("backbone.", self.backbone)]

    def _perform_checks(self):
        super()._perform_checks()
        if not self.input_has_agent_dim or self.centralised:
            raise ValueError(
                f"{type(self).__name__} adapts each agent's own observation (o_i, N_i): it "
                "needs decentralised inputs with an agent dim (every algorithm's policy; "
                "the critics of IPPO, ISAC and IDDPG). Got input_has_agent_dim="
                f"{self.input_has_agent_dim}, centralised={self.centralised}: a centralised "
                "critic (MAPPO, MASAC, MADDPG) reads what no solo critic read, so it is "
                "BenchMARL's own, trained from scratch (model@critic_model=layers/mlp, what "
                "model=mates chooses under those algorithms)."
            )

    def _raise_on_non_finite(self, tensordict: TensorDictBase) -> None:
        for key in self.in_keys:
            value = tensordict.get(key)
            bad = ~torch.isfinite(value)
            if bad.any():
                agent_dim = value.dim() - len(self.input_spec[key].shape)
                agents = bad.movedim(agent_dim, 0).reshape(self.n_agents, -1).any(-1)
                raise ValueError(
                    f"Non-finite {key} (nan or inf) for agent(s) {agents.nonzero().flatten().tolist()} "
                    f"of group '{self.agent_group}', stopped by model.check_finite=true: the "
                    "environment produced it; fix the task (or its normalisation) first."
                )

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.check_finite:
            self._raise_on_non_finite(tensordict)
        inputs = [tensordict.get(key) for key in self.in_keys]
        # e.g. an observation alone: no concatenation to make or undo
        adapted = self.adapter(inputs[0] if len(inputs) == 1 else torch.cat(inputs, dim=-1))
        if self.flat_backbone:
            tensordict.set(self.out_key, self.backbone.model.mlp(adapted))
            return tensordict
        pieces = adapted.split(self.feature_sizes, dim=-1) if len(inputs) > 1 else [adapted]
        solo_view = tensordict.select(*self.in_keys)  # new structure, same tensors
        for key, value in zip(self.in_keys, pieces):
            solo_view.set(key, value)
        # SoloNetwork._forward directly: this call already went through the module wrappers
        solo_view = self.backbone._forward(solo_view)
        tensordict.set(self.out_key, solo_view.get(self.out_key))
        return tensordict


@dataclass
class MatesFields(SoloBackedConfig):
    """The fields every MATES model config has (see :class:`Mates`)."""

    train_head: bool = MISSING
    adapter_init: str = MISSING
    adapter_input_norm: str = MISSING
    check_finite: bool = MISSING

    def needs_solo_view(self) -> bool:
        return self.adapter_init == "solo_view"

    def __post_init__(self):
        super().__post_init__()
        check_options("model", vars(self), {"train_head": "bool", "check_finite": "bool"})
        # the adapter's sizes, of whichever adapter this config has (MatesMlp's, MatesCnn's, both)
        sizes = {"adapter_num_cells": "widths", "adapter_channels": "count"}
        check_options("model", vars(self), {k: rule for k, rule in sizes.items() if hasattr(self, k)},
                      examples={"adapter_num_cells": "[64]", "adapter_channels": 32})
        if self.adapter_init not in ADAPTER_INITS:
            raise ValueError(
                f"model.adapter_init must be one of {ADAPTER_INITS}, got '{self.adapter_init}' "
                "(plain: the paper's adapter; identity: starts as the solo policy; solo_view: "
                "starts as the paper's Solo, N_i unseen)."
            )
        if self.adapter_input_norm not in ADAPTER_INPUT_NORMS:
            raise ValueError(
                f"model.adapter_input_norm must be one of {ADAPTER_INPUT_NORMS}, got "
                f"'{self.adapter_input_norm}' (none: the paper's adapter input; layer: "
                "standardised per sample)."
            )
