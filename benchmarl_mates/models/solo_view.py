"""SoloView: (o_i, N_i) -> (o_i, N_empty), no parameters.

N_i's positions are replaced by what the task's single-agent counterpart shows there (the
lidar's no-hit value, the agent alone in POGEMA's agent channel), so a frozen solo network
reads what it read in training. The positions and values come from the task
(``tasks/solo_view.py``); MATES' algorithms put them into the model config as
``solo_view = {"key": <observation key>, "neighbours": bool list, "fill": float list}``.

Shapes: ``(*batch, n_agents, *f) -> (*batch, n_agents, *f)``, where ``f`` is the
concatenation of the model's inputs (flat) or the one image input: positions of other
inputs (e.g. a Q-network's action) pass unchanged.
"""
from __future__ import annotations

from typing import Any, Dict, Sequence

import torch
from torch import nn


class SoloView(nn.Module):
    """``where(neighbours, fill, x)``; ``neighbours`` and ``fill`` are tensors of the input's
    per-agent shape: buffers, so that they move with the module (TorchRL's collector moves
    parameters and buffers to the sampling device), not persistent (not parameters, not
    state: the task gives them anew, and checkpoints stay as they were)."""

    def __init__(self, neighbours: torch.Tensor, fill: torch.Tensor):
        super().__init__()
        self.register_buffer("neighbours", neighbours.bool(), persistent=False)
        self.register_buffer("fill", fill.float(), persistent=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.where(self.neighbours, self.fill.to(x.dtype), x)


def key_name(key) -> str:
    """The last part of a tensordict key: ``("agents", "observation")`` -> ``"observation"``."""
    return key[-1] if isinstance(key, tuple) else key


def solo_view_for(view: Dict[str, Any], in_keys: Sequence, feature_sizes: Sequence[int], device) -> SoloView:
    """The :class:`SoloView` of a model whose inputs ``in_keys`` (per-agent sizes
    ``feature_sizes``, flat; or one image key) are concatenated on the last dim; the
    observation key ``view["key"]`` gets the view, the others pass."""
    neighbours = torch.as_tensor(view["neighbours"], dtype=torch.bool, device=device)
    fill = torch.as_tensor(view["fill"], dtype=torch.float32, device=device)
    names = [key_name(key) for key in in_keys]
    if view["key"] not in names:
        raise ValueError(f"The solo view is of input '{view['key']}', which this model does not read ({names}).")
    if len(in_keys) == 1:
        return SoloView(neighbours, fill)
    if neighbours.dim() != 1:
        raise ValueError(f"A solo view of image input '{view['key']}' cannot be joined with other inputs {names}.")
    pieces = [
        (neighbours, fill) if name == view["key"] else
        (torch.zeros(size, dtype=torch.bool, device=device), torch.zeros(size, device=device))
        for name, size in zip(names, feature_sizes)
    ]
    return SoloView(torch.cat([p[0] for p in pieces]), torch.cat([p[1] for p in pieces]))
