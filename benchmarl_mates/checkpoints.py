"""Reading BenchMARL checkpoints: the tensors of one trained network, copied into another.

A BenchMARL checkpoint (``checkpoints/checkpoint_<frames>.pt``) stores, per agent group,
the loss module's state dict: ``loss_<group>`` with the actor under
``actor_network_params.*`` and the critic under ``critic_network_params.*`` (PPO),
``qvalue_network_params.*`` (SAC, one slot per Q-network on a leading dim) or
``value_network_params.*`` (DDPG); a Q-value policy (IQL; VDN, QMIX) is DQN's
``value_network_params.*`` or the mixer loss' ``local_value_network_params.*``.
Tensors are matched to the receiving parameters by name suffix, so the wrapping modules
around the network (probabilistic actor, extractors) do not matter.

Files are read with ``torch.load(weights_only=True)``: a checkpoint is user data, and
one that needs the full unpickler (so could run code) is refused, not executed.
"""
from __future__ import annotations

import pickle
import re
from functools import lru_cache
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

import torch

from benchmarl_mates.losses import family_name, held_description, LossDescription

class CheckpointError(ValueError):
    """A checkpoint does not fit the model it is loaded into; the message names the fix."""


#: what a checkpoint that cannot be used asks for, when no setting of the user's named it
UNNAMED_FIX = "point at a readable BenchMARL checkpoints/checkpoint_<frames>.pt"


@lru_cache(maxsize=8)
def _load(path: str, mtime: float) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)


def load_checkpoint(checkpoint: str | Path, fix: str = UNNAMED_FIX) -> dict:
    """The checkpoint's state dict, read without executing code (cached per file version).

    A missing or unreadable file raises :class:`CheckpointError` ending with ``fix``: what
    the caller asks the user to do, naming the setting that gave the path (e.g. "point
    solo.checkpoint at ... or leave it unset"), or, for a cache entry, what the cache does."""
    path = Path(checkpoint).expanduser()
    if path.is_dir():
        raise CheckpointError(f"{path} is a folder, not a checkpoint file: {fix}.")
    if not path.is_file():
        raise CheckpointError(f"Checkpoint not found: {path}: {fix}.")
    try:
        state = _load(str(path), path.stat().st_mtime)
    except pickle.UnpicklingError as error:
        # torch's refusal ends with its reason (an object that needs code, bytes it cannot read), after advice not taken here
        reason = re.search(r"WeightsUnpickler error:\s*(.*)", str(error))
        reason = (reason.group(1) if reason else str(error)).strip().splitlines()[0].split(" was not an allowed")[0]
        raise CheckpointError(
            f"{path} cannot be read as plain tensors (torch.load with weights_only=True: {reason}). It is not read any "
            f"other way, because that could run code from the file: {fix}.") from None
    except Exception as error:  # other bytes fail torch.load in many ways (EOFError, IndexError, RuntimeError...)
        raise CheckpointError(
            f"{path} is not a readable checkpoint ({type(error).__name__}: "
            f"{str(error).splitlines()[0] if str(error) else 'truncated'}): {fix}."
        ) from None
    if not isinstance(state, dict):
        raise CheckpointError(f"{path} holds a {type(state).__name__}, not a BenchMARL checkpoint (a dict of "
                              f"states): {fix}.")
    if not any(isinstance(k, str) and k.startswith("loss_") for k in state):
        raise CheckpointError(f"{path} is not a BenchMARL experiment checkpoint (no 'loss_<group>' entry among "
                              f"{sorted(map(str, state))[:5]}): {fix}.")
    return state


def _loss_state(checkpoint: str | Path, group: str) -> Dict[str, torch.Tensor]:
    """The checkpoint's ``loss_<group>`` state dict; refuses a file that has none."""
    state = load_checkpoint(checkpoint)
    losses = sorted(k for k in state if isinstance(k, str) and k.startswith("loss_"))
    if f"loss_{group}" not in state:
        raise CheckpointError(
            f"Checkpoint {checkpoint} has no agent group '{group}' (it has "
            f"{[k[len('loss_'):] for k in losses]}): the experiment must use the same group "
            "name as this task."
        )
    return state[f"loss_{group}"]


def checkpoint_description(checkpoint: str | Path, group: str) -> LossDescription:
    """The description of the loss that wrote ``loss_<group>``, by the networks it holds
    (``losses.held_description``: its family and where its networks are)."""
    keys = [k for k in _loss_state(checkpoint, group) if isinstance(k, str)]
    description = held_description(keys)
    if description is None:
        raise CheckpointError(f"{checkpoint}: loss_{group} holds none of the networks of BenchMARL's algorithms "
                              f"(its keys begin {sorted({k.split('.')[0] for k in keys})}).")
    return description


def network_state(
    checkpoint: str | Path, group: str, network: str, slot: Optional[int] = None
) -> Dict[str, torch.Tensor]:
    """``{name inside the network: tensor}`` of ``network`` ("actor": the policy, a Q-network
    where the policy is one; or "critic"), where the checkpoint's own loss keeps it.

    ``slot`` picks one Q-network of a loss that stacks several on a leading dim.
    """
    description = checkpoint_description(checkpoint, group)
    held = description.policy if network == "actor" else description.critic_network
    if held is None:
        raise CheckpointError(
            f"Checkpoint {checkpoint} has no {network} network in loss_{group}: it was written by a "
            f"{family_name(description.family)} loss.")
    tensors = {
        key[len(held.prefix):]: value
        for key, value in _loss_state(checkpoint, group).items()
        if key.startswith(held.prefix) and isinstance(value, torch.Tensor) and not key[len(held.prefix):].startswith("__")
    }
    if slot is not None:
        tensors = {key: value[slot] for key, value in tensors.items()}
    return tensors


def agents_held(checkpoint: str | Path, group: str) -> Optional[int]:
    """How many agents the checkpoint's replay buffer holds experience of (``None``: the
    checkpoint has no buffer, e.g. ``exclude_buffer_from_checkpoint``)."""
    buffer = load_checkpoint(checkpoint).get(f"buffer_{group}")
    try:
        observation = buffer["_storage"]["_storage"][group]["observation"]
    except (KeyError, TypeError):
        return None
    return int(observation.shape[1])


def _widths(weights: Sequence[torch.Size]) -> List[int]:
    """The hidden widths of an MLP whose weights (per agent or not) are ``weights``, in order."""
    return [int(w[-2]) for w in weights[:-1]]


def _mismatch_cause(key: str, theirs: torch.Size, ours: torch.Size, source: Dict[str, torch.Tensor],
                    named_params: Sequence[Tuple[str, torch.Tensor]]) -> str:
    """What a weight of shape ``theirs`` (the checkpoint's ``key``) where the model has
    ``ours`` means, and the setting that fixes it: the first layer reads another observation,
    the last one gives another action output, a layer between is another network width."""
    weights = [k for k in source if k.endswith("weight") and source[k].dim() >= 2]
    if weights and key == weights[0] and theirs[:-1] == ours[:-1]:
        return (f"the checkpoint's network reads {theirs[-1]} features, this run's observation gives {ours[-1]} (another "
                "observation: e.g. another lidar ray count). Point solo.checkpoint (or model.checkpoint / "
                "critic_model.checkpoint) at a checkpoint of this task's single-agent counterpart, or leave it unset "
                "to train the solo phase.")
    if weights and key == weights[-1] and theirs[-1] == ours[-1]:
        return (f"the checkpoint's network outputs {theirs[-2]} numbers per agent, this run's {ours[-2]}: another action "
                "type or algorithm (a discrete policy gives one logit or Q-value per action, a continuous one a loc and "
                "a scale per action dimension, a critic one value, or one per action). Train the checkpoint with this "
                "run's experiment.prefer_continuous_actions and algorithm, or set them to the checkpoint's.")
    ours_weights = [p.shape for n, p in named_params if n.endswith("weight") and p.dim() >= 2]
    return (f"the checkpoint's network has hidden widths {_widths([source[k].shape for k in weights])}, this run's "
            f"{_widths(ours_weights)}. Set model.backbone (its num_cells) to the checkpoint's architecture, or point the "
            "checkpoint setting at a run of this run's solo network.")


def _match(name: str, source_keys) -> str:
    matches = [k for k in source_keys if k == name or k.endswith("." + name)]
    if len(matches) != 1:
        raise CheckpointError(
            f"Tensor '{name}' matches {len(matches)} tensors of the checkpoint "
            f"({matches or sorted(source_keys)}): the checkpoint's network and the model "
            "config must be the same architecture."
        )
    return matches[0]


def widened_columns(
    solo: torch.Tensor, shape: torch.Size, input_sizes: Sequence[int]
) -> Optional[torch.Tensor]:
    """A first-layer weight ``solo`` ``(out, d_solo)`` widened to ``shape`` ``(out, d)``.

    The layer reads its input keys concatenated (``input_sizes``, e.g. observation then
    action). The first key, the observation ``(o_i, N_i)``, is taken to have gained
    ``d - d_solo`` trailing features (N_i); the other keys keep their size. Its solo
    columns are copied, the new columns are zero, so the layer computes the solo function
    of o_i at the start. ``None`` where ``solo`` cannot be widened into ``shape`` so.
    """
    grown = shape[-1] - solo.shape[-1]
    if solo.dim() < 2 or solo.shape[:-1] != shape[:-1] or grown <= 0:
        return None
    first = input_sizes[0] - grown  # the observation's solo width
    if first <= 0 or sum(input_sizes) != shape[-1]:
        return None
    wide = solo.new_zeros(shape)
    wide[..., :first] = solo[..., :first]
    wide[..., input_sizes[0]:] = solo[..., first:]
    return wide


@torch.no_grad()
def copy_tensors(
    named_params: Iterable[Tuple[str, torch.Tensor]],
    source: Dict[str, torch.Tensor],
    where: str,
    widen_input_sizes: Optional[Sequence[int]] = None,
) -> None:
    """Copies ``source`` (a trained network's tensors) into ``named_params``.

    Every parameter must find exactly one source tensor of the same shape (a source
    tensor with a leading dim of 1 is broadcast to per-agent parameters), and every source
    tensor must be used: anything else raises :class:`CheckpointError` naming both sides
    (``where`` says which network of which checkpoint). With ``widen_input_sizes`` (the
    sizes of the input keys), a first-layer weight narrower than its parameter is widened
    by :func:`widened_columns` (full fine-tuning on a wider observation).
    """
    used = set()
    named_params = list(named_params)
    for name, param in named_params:
        key = _match(name, source.keys())
        value = source[key]
        if value.shape != param.shape:
            if value.shape[:1] == (1,) and value.shape[1:] == param.shape[1:]:
                value = value.expand_as(param)
            elif widen_input_sizes is not None and (
                wide := widened_columns(value, param.shape, widen_input_sizes)
            ) is not None:
                value = wide
            else:
                raise CheckpointError(
                    f"Shape mismatch: tensor '{name}' is {tuple(param.shape)} but tensor "
                    f"'{key}' of {where} is {tuple(value.shape)}: "
                    + _mismatch_cause(key, value.shape, param.shape, source, named_params)
                )
        param.copy_(value)
        used.add(key)
    unused = sorted(set(source) - used)
    if unused:
        raise CheckpointError(
            f"Tensors {unused} of {where} have no place in the model: the model config "
            "must be the checkpoint network's architecture."
        )
