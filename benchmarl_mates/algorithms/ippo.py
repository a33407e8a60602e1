"""IPPO for MATES: BenchMARL's IPPO loss and updates unchanged; only the trainable
tensors (adapters, value head) reach the two Adam optimizers.

Subclassed because BenchMARL has no hook to keep ``requires_grad=False`` tensors out of
its optimizers; ``model=mates`` selects it for ``algorithm=ippo`` (``conf/mates_variant``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, Type

from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torchrl.objectives import ClipPPOLoss

from benchmarl.algorithms import Ippo, IppoConfig
from benchmarl.algorithms.common import Algorithm

from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.algorithms.shared import shared_parameter_ids, tie_shared_modules
from benchmarl_mates.algorithms.trainable import model_lr, trainable_optimizer_params
from benchmarl_mates.tasks.pogema.task import attach_task_callbacks


class MatesIppo(Ippo):
    """:class:`~benchmarl.algorithms.Ippo` with frozen tensors kept out of the optimizers;
    actor and critic sharing modules train with one optimizer on the summed loss."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._shared_groups = set()
        attach_task_callbacks(self.experiment)

    def get_critic(self, group: str) -> TensorDictModule:
        critic = super().get_critic(group)
        tie_shared_modules(self.get_policy_for_loss(group), critic)
        return critic

    def _get_parameters(self, group: str, loss: ClipPPOLoss) -> Dict[str, Iterable]:
        parameters = super()._get_parameters(group, loss)
        report_parameters(group, loss)
        if shared_parameter_ids(loss.actor_network, loss.critic_network):
            self._shared_groups.add(group)
            together = {id(p): p for ps in parameters.values() for p in ps}
            return trainable_optimizer_params(
                {"loss_objective": list(together.values())},
                {"loss_objective": model_lr(self.model_config)},
            )
        lrs = {
            "loss_objective": model_lr(self.model_config),
            "loss_critic": model_lr(self.critic_model_config),
        }
        return trainable_optimizer_params(parameters, lrs)

    def process_loss_vals(self, group: str, loss_vals: TensorDictBase) -> TensorDictBase:
        loss_vals = super().process_loss_vals(group, loss_vals)
        if group in self._shared_groups:
            loss_vals.set("loss_objective", loss_vals["loss_objective"] + loss_vals["loss_critic"])
            del loss_vals["loss_critic"]
        return loss_vals


@dataclass
class MatesIppoConfig(IppoConfig):
    """IPPO's config, unchanged; selects :class:`MatesIppo`."""

    @staticmethod
    def associated_class() -> Type[Algorithm]:
        return MatesIppo
