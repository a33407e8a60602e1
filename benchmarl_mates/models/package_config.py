"""Model configs whose yaml is this package's: BenchMARL's ``get_from_yaml()`` reads
``benchmarl/conf/model/layers/<class name>.yaml``; ours read
``conf/model/layers/<registry name>.yaml``, the file ``model=layers/<name>`` composes.
A ``defaults`` list in that file is Hydra wiring (the critic an actor brings), not a field."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Optional

from benchmarl.models.common import ModelConfig, parse_model_config
from benchmarl.utils import _read_yaml_config

from benchmarl_mates.conf_dir import layers_yaml


@dataclass
class PackageModelConfig(ModelConfig):
    #: The name the config is registered under in BenchMARL's ``model_config_registry``.
    registry_name: ClassVar[str]

    @classmethod
    def get_from_yaml(cls, path: Optional[str] = None):
        config = _read_yaml_config(layers_yaml(cls.registry_name) if path is None else path)
        config.pop("defaults", None)
        return cls(**parse_model_config(config))
