"""Parameter accounting in Table I's terms: what the optimizers update vs. what is built."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

from torch import nn


@dataclass
class ParameterCounts:
    """``trainable`` = parameters with ``requires_grad`` (what MATES' optimizers update);
    ``parts`` splits everything by role: adapter, value_head, log_alpha, other trainable,
    frozen."""

    trainable: int
    total: int
    parts: Dict[str, int] = field(default_factory=dict)

    def __str__(self) -> str:
        share = 100.0 * self.trainable / max(self.total, 1)
        parts = ", ".join(f"{name} {count:,}" for name, count in self.parts.items())
        return f"trainable {self.trainable:,} of {self.total:,} ({share:.1f}%): {parts}"


def _part(name: str, requires_grad: bool) -> str:
    if not requires_grad:
        return "frozen"
    if name.rsplit(".", 1)[-1] == "log_alpha":
        return "log_alpha"  # SAC's entropy temperature, trained in every variant
    if ".adapter." in f".{name}":
        return "adapter"
    if ".backbone." in f".{name}":
        return "value_head"
    return "trainable"


def count_parameters(module: nn.Module) -> ParameterCounts:
    """Counts each distinct parameter of ``module`` (a loss module or a model) once."""
    parts: Dict[str, int] = {}
    for name, param in module.named_parameters():
        part = _part(name, param.requires_grad)
        parts[part] = parts.get(part, 0) + param.numel()
    trainable = sum(n for part, n in parts.items() if part != "frozen")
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
