"""Mates: pi_MATES(a | o) = pi_solo(a | C_phi(o)), the composition behind MatesMlp and MatesCnn,
and ``MatesConfig`` (``model=mates``), which picks one of them from the observations.

The model's inputs (each ``(*batch, n_agents, *f_k)``; e.g. the observation, or the
observation and the action of a Q-network) are concatenated on the last dim, mapped by
the trainable adapter ``C_phi`` (built by the subclass) to the same shape, split back
into the same keys and fed to the :class:`FrozenBackbone` (the solo network). The
caller's tensordict keeps the raw observation; only the output key is written to it.
Trainable: ``adapter.*`` and, with ``train_head``, the backbone's last layer.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Dict, Optional, Sequence, Type

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models.common import Model, ModelConfig

from benchmarl_mates.models.frozen import FrozenBackbone


class Mates(Model):
    """A trainable adapter in front of a frozen solo network.

    Args:
        backbone (dict): the solo network's model config.
        checkpoint (str): the solo experiment's BenchMARL checkpoint.
        train_head (bool): train the backbone's last layer (MATES critic) or not (MATES-NH).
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
        adapter_init: str,
        lr: Optional[float],
        q_slot: Optional[int] = None,
        **kwargs,
    ):
        super().__init__(**kwargs)  # lr is read from the config by MATES' algorithms
        self.feature_sizes = [self.input_spec[key].shape[-1] for key in self.in_keys]
        self.adapter = self._build_adapter(adapter_init)
        self.backbone = FrozenBackbone(
            backbone=backbone,
            checkpoint=checkpoint,
            train_head=train_head,
            q_slot=q_slot,
            **kwargs,
        )

    def _build_adapter(self, init: str) -> nn.Module:
        """The trainable C_phi, mapping the concatenated inputs to their own shape."""
        raise NotImplementedError

    def _perform_checks(self):
        super()._perform_checks()
        if not self.input_has_agent_dim or self.centralised:
            raise ValueError(
                f"{type(self).__name__} adapts each agent's own observation (o_i, N_i): it "
                "needs decentralised inputs with an agent dim (IPPO/ISAC actors and "
                f"critics). Got input_has_agent_dim={self.input_has_agent_dim}, "
                f"centralised={self.centralised}; use a plain critic "
                "(model@critic_model=layers/mlp) for centralised critics."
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
class MatesConfig(ModelConfig):
    """``model=mates``: :class:`~benchmarl_mates.models.mates_mlp.MatesMlp` for flat
    observations (VMAS), :class:`~benchmarl_mates.models.mates_cnn.MatesCnn` for
    ``(C, H, W)`` images (POGEMA), chosen from the input spec when the model is built.
    The fields of both adapters are here; each model takes its own."""

    backbone: Dict[str, Any] = MISSING
    checkpoint: Optional[str] = MISSING
    train_head: bool = MISSING
    adapter_init: str = MISSING
    adapter_num_cells: Sequence[int] = MISSING
    adapter_activation_class: Type[nn.Module] = MISSING
    adapter_channels: int = MISSING
    lr: Optional[float] = None
    q_slot: Optional[int] = None

    def concrete(self, input_spec) -> ModelConfig:
        """The MatesMlp or MatesCnn config for inputs ``input_spec``."""
        from benchmarl_mates.models.mates_cnn import MatesCnnConfig
        from benchmarl_mates.models.mates_mlp import MatesMlpConfig

        common = dict(
            backbone=self.backbone, checkpoint=self.checkpoint, train_head=self.train_head,
            adapter_init=self.adapter_init, lr=self.lr,
        )
        if any(len(spec.shape) == 4 for spec in input_spec.values(True, True)):
            config = MatesCnnConfig(adapter_channels=self.adapter_channels, **common)
        else:
            config = MatesMlpConfig(
                adapter_num_cells=self.adapter_num_cells,
                adapter_activation_class=self.adapter_activation_class,
                q_slot=self.q_slot,
                **common,
            )
        config.is_critic = self.is_critic
        return config

    def get_model(self, input_spec, *args, **kwargs) -> Model:
        return self.concrete(input_spec).get_model(input_spec, *args, **kwargs)

    @staticmethod
    def associated_class():
        return Mates
