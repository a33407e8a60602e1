"""Model configs whose yaml is this package's: BenchMARL's ``get_from_yaml()`` reads
``benchmarl/conf/model/layers/<class name>.yaml``; ours read
``conf/model/layers/<registry name>.yaml``, the file ``model=layers/<name>`` composes.
A config without a yaml of its own takes its nearest base config's, renamed, with the
fields it gives defaults to set to them; ``register()`` stores that as its ``model=layers/<name>`` node.
A ``defaults`` list in a yaml is Hydra wiring (the critic an actor brings), not a field."""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, ClassVar, Dict, Optional

from benchmarl.models.common import ModelConfig, parse_model_config
from benchmarl.utils import _read_yaml_config

from benchmarl_mates.conf_dir import layers_yaml


def _as_yaml(value: Any) -> Any:
    """A field default as a yaml would spell it (a class by its dotted name)."""
    return f"{value.__module__}.{value.__qualname__}" if isinstance(value, type) else value


@dataclass
class PackageModelConfig(ModelConfig):
    #: The name the config is registered under in BenchMARL's ``model_config_registry``.
    registry_name: ClassVar[str]

    @classmethod
    def has_own_yaml(cls) -> bool:
        """Whether ``conf/model/layers/<registry_name>.yaml`` exists (else its node is stored)."""
        return os.path.exists(layers_yaml(cls.registry_name))

    @classmethod
    def layers_node(cls) -> Dict[str, Any]:
        """The fields of ``model=layers/<registry_name>``, with ``name``, without wiring."""
        yamls = [layers_yaml(c.registry_name) for c in cls.__mro__ if "registry_name" in vars(c)]
        found = next((path for path in yamls if os.path.exists(path)), None)
        node = {} if found is None else dict(_read_yaml_config(found))
        node.pop("defaults", None)
        node["name"] = cls.registry_name
        for f in dataclasses.fields(cls):
            if f.default is not dataclasses.MISSING:
                node[f.name] = _as_yaml(f.default)
        return node

    @classmethod
    def get_from_yaml(cls, path: Optional[str] = None):
        if path is None:
            return cls(**parse_model_config(cls.layers_node()))
        config = _read_yaml_config(path)
        config.pop("defaults", None)
        return cls(**parse_model_config(config))
