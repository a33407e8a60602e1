"""``MatesConfig`` (``model=layers/mates``): MatesMlp for flat observations (VMAS), MatesCnn
for ``(C, H, W)`` images (POGEMA), chosen from the input spec when the model is built.
It holds the fields of both adapters; each model takes its own."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, MISSING
from typing import Sequence, Type

from torch import nn

from benchmarl.models.common import Model, ModelConfig

from benchmarl_mates.models.mates import Mates, MatesFields
from benchmarl_mates.models.mates_cnn import MatesCnnConfig
from benchmarl_mates.models.mates_mlp import MatesMlpConfig


@dataclass
class MatesConfig(MatesFields):
    """Config of MATES for any observation; yaml: ``conf/model/layers/mates.yaml``."""

    registry_name = "mates"
    adapter_num_cells: Sequence[int] = MISSING
    adapter_activation_class: Type[nn.Module] = MISSING
    adapter_channels: int = MISSING

    def concrete(self, input_spec) -> ModelConfig:
        """The MatesMlp or MatesCnn config for inputs ``input_spec``."""
        image = any(len(spec.shape) == 4 for spec in input_spec.values(True, True))
        config_class = MatesCnnConfig if image else MatesMlpConfig
        fields = {f.name for f in dataclasses.fields(config_class)}
        config = config_class(
            **{k: v for k, v in dataclasses.asdict(self).items() if k in fields}
        )
        config.is_critic = self.is_critic
        return config

    def get_model(self, input_spec, *args, **kwargs) -> Model:
        return self.concrete(input_spec).get_model(input_spec, *args, **kwargs)

    @staticmethod
    def associated_class():
        return Mates
