"""Parameter accounting in Table I's terms: what the optimizers update vs. what is built,
split by the role each model gives its parameters (``models/roles.py``)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

from torch import nn

from benchmarl_mates.losses import TEMPERATURE_PARAMETERS
from benchmarl_mates.models.roles import FROZEN, loss_roles, NETWORK


@dataclass
class ParameterCounts:
    """``trainable``: parameters the optimizers update; ``parts``: every parameter by role
    (adapter, value_head, frozen, finetuned, head, network, log_alpha, ...)."""

    trainable: int
    total: int
    parts: Dict[str, int] = field(default_factory=dict)

    def __str__(self) -> str:
        share = 100.0 * self.trainable / max(self.total, 1)
        parts = ", ".join(f"{name} {count:,}" for name, count in self.parts.items())
        return f"trainable {self.trainable:,} of {self.total:,} ({share:.1f}%): {parts}"


def count_parameters(loss: nn.Module) -> ParameterCounts:
    """Counts each distinct parameter of ``loss`` (a loss module or a model) once, by role."""
    roles = loss_roles(loss)
    parts: Dict[str, int] = {}
    trainable = 0
    for name, param in loss.named_parameters():
        if name.rsplit(".", 1)[-1] in TEMPERATURE_PARAMETERS:  # SAC's, trained wherever the actor trains
            role = name.rsplit(".", 1)[-1]
        else:
            role = roles.get(name, NETWORK if param.requires_grad else FROZEN)  # BenchMARL's models
        parts[role] = parts.get(role, 0) + param.numel()
        trainable += param.numel() if param.requires_grad else 0
    return ParameterCounts(trainable=trainable, total=sum(parts.values()), parts=parts)


def experiment_parameter_counts(experiment) -> Dict[str, ParameterCounts]:
    """Per agent group: counts over the loss module, with ``trainable`` taken from what the
    experiment's optimizers really hold."""
    counts = {}
    for group, loss in experiment.losses.items():
        group_counts = count_parameters(loss)
        in_optimizers = {
            id(p): p
            for optimizer in experiment.optimizers[group].values()
            for param_group in optimizer.param_groups
            for p in param_group["params"]
        }
        group_counts.trainable = sum(p.numel() for p in in_optimizers.values())
        counts[group] = group_counts
    return counts


def report_parameters(group: str, loss: nn.Module) -> ParameterCounts:
    """Prints the split for ``group`` at setup and returns it."""
    counts = count_parameters(loss)
    print(f"[benchmarl-mates] {group}: {counts}", flush=True)
    return counts
