"""The one way this package makes an algorithm class and its config: a BenchMARL
``Algorithm`` subclass with behaviours before it in the bases, and a BenchMARL
``AlgorithmConfig`` subclass with their config fields (and any settings nodes) that
selects it. Both are module attributes of the caller's module, so that configs pickle.
"""
from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any, Dict, Optional, Sequence, Tuple

from benchmarl_mates.losses import LossDescription


def settings_node(name: str) -> Tuple[str, type, Any]:
    """A settings node field of a config (e.g. ``solo``): a dict, so that BenchMARL's reload
    can update it."""
    return name, Dict[str, Any], field(default_factory=dict)


def algorithm_classes(
    title: str,
    bases: Sequence[type],
    config_base: type,
    module: str,
    doc: str,
    description: Optional[LossDescription] = None,
    nodes: Sequence[str] = (),
) -> Tuple[type, type]:
    """``(<title>, <title>Config)``: the algorithm class on ``bases`` (behaviours first),
    with ``description`` (if given), and its config on ``config_base``, with the
    ``config_fields`` of every base that declares them, then the settings ``nodes``."""
    namespace = {"__module__": module, "__doc__": doc}
    if description is not None:
        namespace["description"] = description
    algorithm = type(title, tuple(bases), namespace)
    own = [b for b in bases if "config_fields" in vars(b)]
    fields = [*((f, t, field(default=d)) for b in own for f, t, d in vars(b)["config_fields"]),
              *(settings_node(n) for n in nodes)]
    config = dataclasses.make_dataclass(
        f"{title}Config", fields, bases=(config_base,),
        namespace={
            "associated_class": staticmethod(lambda: algorithm),
            "__doc__": f"{config_base.__name__}{''.join(f', the ``{n}`` settings' for n in nodes)}; selects "
                       f":class:`{title}`.",
        },
    )
    config.__module__ = module
    return algorithm, config
