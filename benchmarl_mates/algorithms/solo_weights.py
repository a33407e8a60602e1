"""The solo weights written where a built loss reads them: one function for every
algorithm and every source of the weights.

TorchRL's losses train functional copies of their networks (``<network>_params``), made
when the loss is built; SAC's ``SACLoss`` expands its one Q-module into
``num_qvalue_nets`` slots by re-sampling every parameter (``uniform_`` between min and
max, ``convert_to_functional`` in ``torchrl/objectives/common.py``), and the targets are
copies of the online ones. So once a loss is built, :func:`write_solo_weights` writes,
for each network of its description (``losses.py``):

- solo network: its weights from their source (the solo checkpoint, Q-network ``i`` into
  slot ``i``, or an outside network's own), into the loss's copy, every slot;
- adapter of a stacked network: a fresh, independently initialised one per slot
  (``new_adapter()``), so the slots do not start as one;
- targets: copies of the online ones.

A frozen random backbone keeps what the loss holds. Trainable flags are the roles'
(``models/roles.apply_roles``), every slot alike.
"""
from __future__ import annotations

import torch
from torchrl.objectives import LossModule

from benchmarl_mates.losses import LossDescription
from benchmarl_mates.models.roles import role_models


@torch.no_grad()
def write_solo_weights(loss: LossModule, description: LossDescription) -> None:
    """Writes the solo weights (and fresh per-slot adapters, and the targets) into ``loss``,
    a loss of the algorithm ``description`` describes."""
    for network in description.networks:
        online = getattr(loss, network.params).flatten_keys(".")
        slots = getattr(loss, network.slots) if network.slots is not None else None
        for path, model in role_models(getattr(loss, network.module)):
            prefix = f"{path}." if path else ""
            for inner, solo in model.solo_networks():
                names = [name for name, _ in solo.model.named_parameters()]
                for slot in range(slots) if slots is not None else [None]:
                    params = [(n, online[f"{prefix}{inner}model.{n}"]) for n in names]
                    solo.write_solo_weights(params if slot is None else [(n, p[slot]) for n, p in params], slot=slot)
            new_adapter = getattr(model, "new_adapter", None)
            for slot in range(slots if slots is not None and new_adapter is not None else 0):
                for name, value in new_adapter().named_parameters():
                    online[f"{prefix}adapter.{name}"][slot].copy_(value)
        if network.target is not None:
            target = getattr(loss, network.target).flatten_keys(".")
            for key, param in online.items():
                target[key].copy_(param)
