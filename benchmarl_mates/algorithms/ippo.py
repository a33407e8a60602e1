"""IPPO for MATES: BenchMARL's IPPO loss and updates unchanged; only the trainable
tensors (adapters, value head) reach the two Adam optimizers.

Subclassed because BenchMARL has no hook to keep ``requires_grad=False`` tensors out of
its optimizers; ``model=mates`` selects it for ``algorithm=ippo`` (``conf/mates_variant``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, Type

from torchrl.objectives import ClipPPOLoss

from benchmarl.algorithms import Ippo, IppoConfig
from benchmarl.algorithms.common import Algorithm

from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.algorithms.trainable import model_lr, trainable_optimizer_params


class MatesIppo(Ippo):
    """:class:`~benchmarl.algorithms.Ippo` with frozen tensors kept out of the optimizers."""

    def _get_parameters(self, group: str, loss: ClipPPOLoss) -> Dict[str, Iterable]:
        parameters = super()._get_parameters(group, loss)
        report_parameters(group, loss)
        lrs = {
            "loss_objective": model_lr(self.model_config),
            "loss_critic": model_lr(self.critic_model_config),
        }
        return trainable_optimizer_params(parameters, lrs)


@dataclass
class MatesIppoConfig(IppoConfig):
    """IPPO's config, unchanged; selects :class:`MatesIppo`."""

    @staticmethod
    def associated_class() -> Type[Algorithm]:
        return MatesIppo
