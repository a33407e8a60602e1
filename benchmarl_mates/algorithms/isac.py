"""ISAC for MATES: BenchMARL's ISAC loss and updates unchanged, with TorchRL's SAC trap handled.

``SACLoss`` with ``num_qvalue_nets=2`` expands the one Q-module it is given into two by
re-sampling its parameters (``uniform_`` between their min and max) and marks them all
trainable (``convert_to_functional`` in ``torchrl/objectives/common.py``). So the weights
that training reads live in ``loss.qvalue_network_params`` (and the target copy
``target_qvalue_network_params``), each with a leading Q-slot dim, and are written
there after the loss is built:

- frozen backbone: solo Q-network ``i`` into slot ``i``, online and target;
- value head (last ``Linear(256,1)``): solo weights too, trainable under MATES only;
- adapter: a fresh, independently initialised joint (observation, action) adapter per slot.

Only trainable tensors (actor adapter, Q adapters, MATES' Q heads, SAC's log-alpha)
reach the optimizers.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, Tuple, Type

import torch
from tensordict.nn import TensorDictModule
from torchrl.objectives import LossModule

from benchmarl.algorithms import Isac, IsacConfig
from benchmarl.algorithms.common import Algorithm

from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.algorithms.trainable import model_lr, trainable_optimizer_params
from benchmarl_mates.models.adapter import ObservationAdapter
from benchmarl_mates.models.frozen import FrozenBackboneConfig, last_layer_names
from benchmarl_mates.models.mates import MatesConfig
from benchmarl_mates.models.mates_mlp import MatesMlpConfig
from benchmarl_mates.tasks.pogema.task import attach_task_callbacks
from benchmarl_mates.transfer.weights import copy_solo_tensors, solo_network_state

_BACKBONE = "backbone.model."
_ADAPTER = "adapter.mlp."


class MatesIsac(Isac):
    """:class:`~benchmarl.algorithms.Isac` whose Q-slots hold the solo Q-networks."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        attach_task_callbacks(self.experiment)

    def _get_loss(
        self, group: str, policy_for_loss: TensorDictModule, continuous: bool
    ) -> Tuple[LossModule, bool]:
        loss, use_target = super()._get_loss(group, policy_for_loss, continuous)
        if isinstance(self.critic_model_config, (MatesConfig, MatesMlpConfig, FrozenBackboneConfig)):
            self._transfer_q_networks(group, loss)
        return loss, use_target

    @torch.no_grad()
    def _transfer_q_networks(self, group: str, loss: LossModule) -> None:
        config = self.critic_model_config
        online = loss.qvalue_network_params.flatten_keys(".")
        backbone = {k: p for k, p in online.items() if _BACKBONE in k}
        if config.checkpoint is not None:
            self._load_solo_slots(config.checkpoint, group, loss.num_qvalue_nets, backbone)
        heads = set(last_layer_names(backbone)) if config.train_head else set()
        for key, param in backbone.items():
            param.requires_grad_(key in heads)
        if isinstance(config, (MatesConfig, MatesMlpConfig)):
            self._init_adapters(group, online, loss.num_qvalue_nets)
        # Target Q-networks start from the online ones (the solo weights).
        target = loss.target_qvalue_network_params.flatten_keys(".")
        for key, param in online.items():
            target[key].copy_(param)

    @staticmethod
    def _load_solo_slots(checkpoint: str, group: str, n_slots: int, backbone) -> None:
        """Solo Q-network ``i`` -> slot ``i`` of every backbone tensor."""
        solo = solo_network_state(checkpoint, group, "critic")
        if any(v.shape[0] != n_slots for v in solo.values()):
            raise ValueError(
                f"The solo critic in {checkpoint} does not hold {n_slots} Q-networks: "
                "train the solo phase with the same algorithm (num_qvalue_nets)."
            )
        copy_solo_tensors(
            ((k.split(_BACKBONE, 1)[1], p) for k, p in backbone.items()),
            solo,
            where=f"the solo Q-networks in {checkpoint}",
        )

    def _init_adapters(self, group: str, online, n_slots: int) -> None:
        """A freshly initialised joint (observation, action) adapter in every Q-slot."""
        config = self.critic_model_config
        first = next(v for k, v in online.items() if _ADAPTER in k)  # first layer's weight
        for slot in range(n_slots):
            fresh = ObservationAdapter(
                n_features=first.shape[-1],
                n_agents=len(self.group_map[group]),
                share_params=self.share_param_critic,
                num_cells=config.adapter_num_cells,
                activation_class=config.adapter_activation_class,
                init=config.adapter_init,
                device=self.device,
            ).mlp
            for name, value in fresh.named_parameters():
                (key,) = [k for k in online.keys() if k.endswith(_ADAPTER + name)]
                online[key][slot].copy_(value)

    def _get_parameters(self, group: str, loss: LossModule) -> Dict[str, Iterable]:
        parameters = super()._get_parameters(group, loss)
        report_parameters(group, loss)
        lrs = {
            "loss_actor": model_lr(self.model_config),
            "loss_qvalue": model_lr(self.critic_model_config),
        }
        return trainable_optimizer_params(parameters, lrs)


@dataclass
class MatesIsacConfig(IsacConfig):
    """ISAC's config, unchanged; selects :class:`MatesIsac`."""

    @staticmethod
    def associated_class() -> Type[Algorithm]:
        return MatesIsac
