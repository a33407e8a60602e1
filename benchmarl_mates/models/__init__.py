"""The models of benchmarl-mates, one per module; :func:`package_model_configs` finds them."""
from __future__ import annotations

import importlib
import pkgutil
from typing import List, Type

from benchmarl_mates.models.package_config import PackageModelConfig


def _subclasses(cls: type) -> List[type]:
    return [c for sub in cls.__subclasses__() for c in (sub, *_subclasses(sub))]


def package_model_configs() -> List[Type[PackageModelConfig]]:
    """Every model config of this package that has a registry name (each module of this
    folder is imported, so a new model needs no list to be added to)."""
    for module in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{module.name}")
    return [c for c in _subclasses(PackageModelConfig) if "registry_name" in vars(c)]
