"""ISAC's behaviour under MATES (:class:`SoloQSlots`): BenchMARL's ISAC loss and updates
unchanged, with TorchRL's SAC trap handled.

``SACLoss`` with ``num_qvalue_nets=2`` expands the one Q-module it is given into two by
re-sampling its parameters (``uniform_`` between their min and max) and marks them all
trainable (``convert_to_functional`` in ``torchrl/objectives/common.py``). So the weights
that training reads live in ``loss.qvalue_network_params`` (and the target copy
``target_qvalue_network_params``), each with a leading Q-slot dim, and are written
there after the loss is built, for every model that declares a solo network
(``solo_networks()``) and roles (``parameter_roles()``):

- solo network: solo Q-network ``i`` into slot ``i`` (the frozen random backbone keeps
  the loss's random slots);
- trainable flags: from the model's roles, by ``apply_roles`` on the whole loss
  (``MatesAlgorithm._get_loss``; frozen stays frozen in every slot);
- adapter: a fresh, independently initialised joint (observation, action) adapter per
  slot (``new_adapter()``);
- target Q-networks: copies of the online ones.

Only trainable tensors reach the optimizers. SAC's entropy temperature trains in every
variant, except where the actor has nothing to train (Solo, random policy: ``common.py``).

The critic warm-up (``algorithm.critic_warmup_frames``) is ``algorithms/warmup.py``'s.
"""
from __future__ import annotations

from typing import Dict, Tuple

import torch
from tensordict.nn import TensorDictModule
from torchrl.objectives import LossModule

from benchmarl_mates.models.roles import role_models, SoloBackedConfig


class SoloQSlots:
    """Behaviour of MATES' ISAC: SAC's Q-slots hold the solo Q-networks, each behind its own
    adapter."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        critic = self.critic_model_config
        if isinstance(critic, SoloBackedConfig) and critic.q_slot is None:
            critic.q_slot = 0  # the module is built from solo Q-network 0; every slot is filled

    def _get_loss(
        self, group: str, policy_for_loss: TensorDictModule, continuous: bool
    ) -> Tuple[LossModule, bool]:
        loss, use_target = super()._get_loss(group, policy_for_loss, continuous)
        self._fill_q_slots(group, loss)
        # Q-networks with nothing to train keep target == online: no target updater
        trains_q = any(p.requires_grad for p in loss.qvalue_network_params.values(True, True))
        return loss, use_target and trains_q

    @torch.no_grad()
    def _fill_q_slots(self, group: str, loss: LossModule) -> None:
        online = loss.qvalue_network_params.flatten_keys(".")
        n_slots = loss.num_qvalue_nets
        for path, model in role_models(loss.qvalue_network):
            prefix = f"{path}." if path else ""
            for inner, solo in model.solo_networks():
                if solo.checkpoint is None:
                    continue
                names = [name for name, _ in solo.model.named_parameters()]
                for slot in range(n_slots):
                    params = [(n, online[f"{prefix}{inner}model.{n}"][slot]) for n in names]
                    solo.load_solo(params, slot=slot)
            new_adapter = getattr(model, "new_adapter", None)
            for slot in range(n_slots if new_adapter is not None else 0):
                for name, value in new_adapter().named_parameters():
                    online[f"{prefix}adapter.{name}"][slot].copy_(value)
        target = loss.target_qvalue_network_params.flatten_keys(".")
        for key, param in online.items():
            target[key].copy_(param)

    def solo_checks(self) -> Dict:
        return {**super().solo_checks(), "q_networks": self.num_qvalue_nets}
