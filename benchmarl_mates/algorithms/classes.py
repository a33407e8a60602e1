"""The one way this package makes an algorithm class and its config: a BenchMARL
``Algorithm`` subclass with behaviours before it in the bases, and a BenchMARL
``AlgorithmConfig`` subclass with their config fields (and any settings nodes) that
selects it. Both are module attributes of the caller's module, so that configs pickle.

The config's ``get_algorithm`` (BenchMARL's one call that sees the built task and every
config before any model) runs the prerequisite step first, then builds the algorithm,
whose constructor runs nothing. The step is a layer above (``prerequisites/step.py``): it
joins :data:`PREREQUISITE_STEP` when the package registers, as models and tasks join
BenchMARL's registries.
"""
from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from benchmarl_mates.losses import LossDescription

#: the prerequisite step, ``step(config, experiment) -> what the constructor is handed as
#: prepared``: set by the package's ``register()``
PREREQUISITE_STEP: List[Callable[[Any, Any], None]] = []


def _get_algorithm(self, experiment):
    """The prerequisite step, then the algorithm as BenchMARL's ``get_algorithm`` builds it,
    also handed what the step prepared (BenchMARL's passes the config's fields alone)."""
    if not PREREQUISITE_STEP:
        raise RuntimeError(f"{type(self).__name__}: no prerequisite step is registered; import benchmarl_mates "
                           "(its register() adds it) before building an experiment.")
    prepared = PREREQUISITE_STEP[0](self, experiment)
    return self.associated_class()(**self.__dict__, experiment=experiment, prepared=prepared)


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
    ``config_fields`` of every base that declares them (``(name, type, default, rule,
    optional)``: the step checks each by ``option_checks.check_option``), then the settings
    ``nodes``."""
    namespace = {"__module__": module, "__doc__": doc}
    if description is not None:
        namespace["description"] = description
    algorithm = type(title, tuple(bases), namespace)
    own = [b for b in bases if "config_fields" in vars(b)]
    fields = [*((f, t, field(default=d)) for b in own for f, t, d, *_ in vars(b)["config_fields"]),
              *(settings_node(n) for n in nodes)]
    config = dataclasses.make_dataclass(
        f"{title}Config", fields, bases=(config_base,),
        namespace={
            "associated_class": staticmethod(lambda: algorithm),
            "get_algorithm": _get_algorithm,
            "__doc__": f"{config_base.__name__}{''.join(f', the ``{n}`` settings' for n in nodes)}; selects "
                       f":class:`{title}`.",
        },
    )
    config.__module__ = module
    return algorithm, config
