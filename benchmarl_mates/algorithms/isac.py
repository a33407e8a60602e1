"""ISAC's behaviour under MATES (:class:`SoloQSlots`): BenchMARL's ISAC loss and updates
unchanged, with TorchRL's SAC trap handled.

``SACLoss`` with ``num_qvalue_nets=2`` expands the one Q-module it is given into two by
re-sampling its parameters and marks them all trainable; the weights training reads live in
``loss.qvalue_network_params`` (and the target copy), with a leading Q-slot dim. The solo
Q-network ``i`` goes into slot ``i``, with a fresh adapter per slot, by the fill every MATES
algorithm runs on its built loss (``algorithms/solo_weights.py``; the prerequisite step
builds the module from solo Q-network 0 and checks that the solo checkpoint holds as many
Q-networks as there are slots); here: Q-networks with nothing to train keep target ==
online (no target updater).

Only trainable tensors reach the optimizers. SAC's entropy temperature trains in every
variant, except where the actor has nothing to train (Solo, random policy: ``common.py``).

The critic warm-up (``algorithm.critic_warmup_frames``) is ``algorithms/warmup.py``'s.
"""
from __future__ import annotations

from typing import Tuple

from tensordict.nn import TensorDictModule
from torchrl.objectives import LossModule



class SoloQSlots:
    """Behaviour of MATES' ISAC: SAC's Q-slots hold the solo Q-networks, each behind its own
    adapter."""

    def _get_loss(
        self, group: str, policy_for_loss: TensorDictModule, continuous: bool
    ) -> Tuple[LossModule, bool]:
        loss, use_target = super()._get_loss(group, policy_for_loss, continuous)
        # Q-networks with nothing to train keep target == online: no target updater
        trains_q = any(p.requires_grad for p in getattr(loss, self.description.critic_network.params).values(True, True))
        return loss, use_target and trains_q
