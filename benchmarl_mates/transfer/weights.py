"""Weight transfer: tensors of a BenchMARL solo checkpoint -> the frozen backbone of a MATES model.

A BenchMARL checkpoint (``checkpoints/checkpoint_<frames>.pt``) stores, per agent group,
the loss module's state dict: ``loss_<group>`` with the actor under
``actor_network_params.*`` and the critic under ``critic_network_params.*`` (IPPO) or
``qvalue_network_params.*`` (SAC-style, one slot per Q-network on a leading dim).
Tensors are matched to the backbone by parameter-name suffix, so the wrapping modules
around the solo network (probabilistic actor, extractors) do not matter.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Dict, Iterable, Optional, Tuple

import torch
from torch import nn

#: Where each network of a solo experiment lives inside its loss state dict.
NETWORK_PREFIXES = {
    "actor": ("actor_network_params.",),
    "critic": ("critic_network_params.", "qvalue_network_params.", "value_network_params."),
}


class SoloCheckpointError(ValueError):
    """The solo checkpoint does not fit the multi-agent model; the message names the fix."""


@lru_cache(maxsize=8)
def _load_checkpoint(path: str, mtime: float) -> dict:
    # BenchMARL checkpoints hold TensorDict state, which needs the full unpickler.
    return torch.load(path, map_location="cpu", weights_only=False)


def solo_network_state(
    checkpoint: str, group: str, network: str, slot: Optional[int] = None
) -> Dict[str, torch.Tensor]:
    """Returns ``{name inside the network: tensor}`` for ``network`` ("actor" or "critic").

    ``slot`` picks one Q-network of a loss that stacks several on a leading dim.
    """
    path = Path(checkpoint).expanduser()
    if not path.is_file():
        raise SoloCheckpointError(
            f"Solo checkpoint not found: {path}. Leave solo.checkpoint unset to train the "
            "solo phase, or point it at a BenchMARL checkpoints/checkpoint_<frames>.pt of "
            "the single-agent experiment."
        )
    state = _load_checkpoint(str(path), path.stat().st_mtime)
    losses = sorted(k for k in state if k.startswith("loss_"))
    if not losses:
        raise SoloCheckpointError(
            f"{path} is not a BenchMARL experiment checkpoint (no 'loss_<group>' entry)."
        )
    if f"loss_{group}" not in state:
        raise SoloCheckpointError(
            f"Solo checkpoint {path} has no agent group '{group}' (it has "
            f"{[k[len('loss_'):] for k in losses]}): the solo experiment must use the "
            "same group name as the multi-agent task."
        )
    loss_state = state[f"loss_{group}"]
    for prefix in NETWORK_PREFIXES[network]:
        tensors = {
            key[len(prefix) :]: value
            for key, value in loss_state.items()
            if key.startswith(prefix)
            and isinstance(value, torch.Tensor)
            and not key[len(prefix) :].startswith("__")
        }
        if tensors:
            break
    else:
        raise SoloCheckpointError(
            f"Solo checkpoint {path} has no {network} network in loss_{group} "
            f"(looked for {NETWORK_PREFIXES[network]})."
        )
    if slot is not None:
        tensors = {key: value[slot] for key, value in tensors.items()}
    return tensors


def _match(name: str, source_keys) -> str:
    matches = [k for k in source_keys if k == name or k.endswith("." + name)]
    if len(matches) != 1:
        raise SoloCheckpointError(
            f"Backbone tensor '{name}' matches {len(matches)} tensors of the solo "
            f"checkpoint ({matches or sorted(source_keys)}): the solo network and the "
            "backbone config must be the same architecture."
        )
    return matches[0]


@torch.no_grad()
def copy_solo_tensors(
    named_params: Iterable[Tuple[str, torch.Tensor]],
    source: Dict[str, torch.Tensor],
    where: str,
) -> None:
    """Copies ``source`` (a solo network's tensors) into ``named_params``.

    Every parameter must find exactly one solo tensor of the same shape (a solo tensor
    with a leading dim of 1 is broadcast to per-agent parameters), and every solo
    tensor must be used: anything else raises :class:`SoloCheckpointError` naming both
    sides (``where`` says which solo network of which checkpoint).
    """
    used = set()
    for name, param in named_params:
        key = _match(name, source.keys())
        value = source[key]
        if value.shape != param.shape:
            if value.shape[:1] == (1,) and value.shape[1:] == param.shape[1:]:
                value = value.expand_as(param)
            else:
                raise SoloCheckpointError(
                    f"Shape mismatch: backbone tensor '{name}' is {tuple(param.shape)} but "
                    f"tensor '{key}' of {where} is {tuple(value.shape)}. The solo "
                    "experiment was trained on a different observation or action format "
                    "(e.g. another lidar ray count): retrain the solo phase on this "
                    "task's single-agent counterpart."
                )
        param.copy_(value)
        used.add(key)
    unused = sorted(set(source) - used)
    if unused:
        raise SoloCheckpointError(
            f"Tensors {unused} of {where} have no place in the backbone: the backbone "
            "config must be the solo network's architecture."
        )


def load_solo_weights(
    module: nn.Module,
    checkpoint: str,
    group: str,
    network: str,
    slot: Optional[int] = None,
) -> None:
    """Copies the solo ``network`` ("actor"/"critic") of ``checkpoint`` into every
    parameter of ``module`` (see :func:`copy_solo_tensors`)."""
    copy_solo_tensors(
        module.named_parameters(),
        solo_network_state(checkpoint, group, network, slot),
        where=f"the solo {network} in {checkpoint}",
    )
