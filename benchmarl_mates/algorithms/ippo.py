"""IPPO for this package's models: BenchMARL's IPPO loss and updates unchanged, with the
models prepared and only trainable tensors in its two Adam optimizers
(:class:`~benchmarl_mates.algorithms.common.MatesAlgorithm`).

Subclassed because BenchMARL has no hook to keep ``requires_grad=False`` tensors out of
its optimizers; this package's model yamls select it for ``algorithm=ippo``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, Type

from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torchrl.objectives import ClipPPOLoss

from benchmarl.algorithms import Ippo, IppoConfig
from benchmarl.algorithms.common import Algorithm

from benchmarl_mates.algorithms.common import MatesAlgorithm, model_lr, trainable_param_groups
from benchmarl_mates.algorithms.shared import shared_parameter_ids, tie_shared_modules


class MatesIppo(MatesAlgorithm, Ippo):
    """:class:`~benchmarl.algorithms.Ippo` for this package's models; actor and critic
    sharing modules train with one optimizer on the summed loss."""

    actor_loss = "loss_objective"
    critic_loss = "loss_critic"

    @property
    def config_class(self):
        return MatesIppoConfig

    def __init__(self, **kwargs):
        self._shared_groups = set()
        super().__init__(**kwargs)

    def get_critic(self, group: str) -> TensorDictModule:
        critic = super().get_critic(group)
        tie_shared_modules(self.get_policy_for_loss(group), critic)
        return critic

    def _get_parameters(self, group: str, loss: ClipPPOLoss) -> Dict[str, Iterable]:
        parameters = super()._get_parameters(group, loss)
        if not shared_parameter_ids(loss.actor_network, loss.critic_network):
            return parameters
        self._shared_groups.add(group)
        together = {id(p): p for groups in parameters.values() for g in groups for p in g["params"]}
        return trainable_param_groups(
            {self.actor_loss: together.values()}, {self.actor_loss: model_lr(self.model_config)}
        )

    def process_loss_vals(self, group: str, loss_vals: TensorDictBase) -> TensorDictBase:
        loss_vals = super().process_loss_vals(group, loss_vals)
        if group in self._shared_groups:
            loss_vals.set("loss_objective", loss_vals["loss_objective"] + loss_vals["loss_critic"])
            del loss_vals["loss_critic"]
        return loss_vals


@dataclass
class MatesIppoConfig(IppoConfig):
    """IPPO's config and the ``solo`` settings; selects :class:`MatesIppo`."""

    #: the ``solo`` node: fields of :class:`RunSettings` (a dict, so that BenchMARL's
    #: reload can update it from a run's saved config)
    solo: Dict[str, Any] = field(default_factory=dict)

    @staticmethod
    def associated_class() -> Type[Algorithm]:
        return MatesIppo
