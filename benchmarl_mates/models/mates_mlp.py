"""MatesMlp: pi_MATES(a | o) = pi_solo(a | C_phi(o)) for flat feature observations.

The model's inputs (each ``(*batch, n_agents, f_k)``, e.g. the observation, or the
observation and the action of a Q-network) are concatenated to ``d = sum f_k``, mapped
``d -> d`` by a trainable :class:`ObservationAdapter`, split back into the same keys and
fed to the :class:`FrozenBackbone` (the solo network). The caller's tensordict keeps the
raw observation; only the output key is written to it.
Trainable: ``adapter.*`` and, with ``train_head``, the backbone's last layer.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Dict, Optional, Sequence, Type

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models.common import Model, ModelConfig

from benchmarl_mates.models.adapter import ObservationAdapter
from benchmarl_mates.models.frozen import FrozenBackbone


class MatesMlp(Model):
    """Adapter ``d -> adapter_num_cells -> d`` in front of a frozen solo network.

    Args:
        backbone (dict): the solo network's model config (BenchMARL ``layers/mlp`` in the paper).
        checkpoint (str): the solo experiment's BenchMARL checkpoint.
        train_head (bool): train the backbone's last layer (MATES critic) or not (MATES-NH).
        adapter_num_cells (list of int): hidden widths of the adapter (``[64]`` in the paper).
        adapter_activation_class (type): adapter activation (``torch.nn.Tanh`` in the paper).
        adapter_init (str): ``plain`` (paper) or ``identity`` (residual, zero last layer).
        lr (float, optional): learning rate of this model's trainable tensors; ``None``
            uses ``experiment.lr``.
        q_slot (int, optional): which Q-network of a multi-Q solo critic to load.
    """

    def __init__(
        self,
        backbone: Dict[str, Any],
        checkpoint: Optional[str],
        train_head: bool,
        adapter_num_cells: Sequence[int],
        adapter_activation_class: Type[nn.Module],
        adapter_init: str,
        lr: Optional[float],
        q_slot: Optional[int] = None,
        **kwargs,
    ):
        super().__init__(**kwargs)
        self.lr = lr
        self.feature_sizes = [
            self.input_spec[key].shape[-1] for key in self.in_keys
        ]
        self.adapter = ObservationAdapter(
            n_features=sum(self.feature_sizes),
            n_agents=self.n_agents,
            share_params=self.share_params,
            num_cells=adapter_num_cells,
            activation_class=adapter_activation_class,
            init=adapter_init,
            device=self.device,
        )
        self.backbone = FrozenBackbone(
            backbone=backbone,
            checkpoint=checkpoint,
            train_head=train_head,
            q_slot=q_slot,
            **kwargs,
        )

    def _perform_checks(self):
        super()._perform_checks()
        if not self.input_has_agent_dim or self.centralised:
            raise ValueError(
                "MatesMlp adapts each agent's own observation (o_i, N_i): it needs "
                "decentralised inputs with an agent dim (IPPO/ISAC actors and critics). "
                f"Got input_has_agent_dim={self.input_has_agent_dim}, "
                f"centralised={self.centralised}; use a plain critic "
                "(model@critic_model=layers/mlp) for centralised critics."
            )
        for key in self.in_keys:
            shape = self.input_spec[key].shape
            if len(shape) != 2 or shape[0] != self.n_agents:
                raise ValueError(
                    f"MatesMlp maps flat per-agent feature vectors of shape (n_agents, d); "
                    f"input {key} has shape {tuple(shape)}. Image observations need "
                    "MatesCnn; other layouts need flattening in the task."
                )

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        features = torch.cat([tensordict.get(key) for key in self.in_keys], dim=-1)
        adapted = self.adapter(features).split(self.feature_sizes, dim=-1)
        solo_view = tensordict.select(*self.in_keys)  # new structure, same tensors
        for key, value in zip(self.in_keys, adapted):
            solo_view.set(key, value)
        solo_view = self.backbone(solo_view)
        tensordict.set(self.out_key, solo_view.get(self.out_key))
        return tensordict


@dataclass
class MatesMlpConfig(ModelConfig):
    """Config of :class:`MatesMlp`; yaml: ``conf/model/mates.yaml``."""

    backbone: Dict[str, Any] = MISSING
    checkpoint: Optional[str] = MISSING
    train_head: bool = MISSING
    adapter_num_cells: Sequence[int] = MISSING
    adapter_activation_class: Type[nn.Module] = MISSING
    adapter_init: str = MISSING
    lr: Optional[float] = None
    q_slot: Optional[int] = None

    @staticmethod
    def associated_class():
        return MatesMlp
