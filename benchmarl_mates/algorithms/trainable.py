"""What reaches the optimizers: BenchMARL hands every loss parameter to Adam, frozen ones
included; MATES' algorithms hand over only those with ``requires_grad``."""
from __future__ import annotations

from typing import Dict, Iterable, List, Optional

import torch


def trainable_param_groups(
    params: Iterable[torch.Tensor], lr: Optional[float]
) -> List[Dict]:
    """One Adam param group of the trainable tensors in ``params`` (with ``lr`` if given)."""
    group = {"params": [p for p in params if p.requires_grad]}
    if lr is not None:
        group["lr"] = lr
    return [group]


def model_lr(model_config) -> Optional[float]:
    """The model config's own learning rate (MATES models have one), else ``None``."""
    return getattr(model_config, "lr", None)


def trainable_optimizer_params(
    parameters: Dict[str, Iterable[torch.Tensor]], lrs: Dict[str, Optional[float]]
) -> Dict[str, List[Dict]]:
    """BenchMARL's ``{loss name: parameters}`` -> ``{loss name: [trainable param group]}``.

    A loss with nothing to train (e.g. the Solo baseline's) is dropped: it gets no
    optimizer, which BenchMARL's update loop allows."""
    groups = {
        name: trainable_param_groups(params, lrs.get(name))
        for name, params in parameters.items()
    }
    return {name: group for name, group in groups.items() if group[0]["params"]}
