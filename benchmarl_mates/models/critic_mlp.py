"""BenchMARL's MLP as a critic trained from scratch, with a learning rate of its own.

A centralised critic (MAPPO, MASAC, MADDPG) never read a solo run's input, so MATES' methods
train BenchMARL's own ``Mlp`` there; this config is BenchMARL's ``MlpConfig`` plus ``lr``
(``critic_model.lr``; ``None``: ``experiment.lr``), which MATES' algorithms give the critic's
optimizer. Everything else is BenchMARL's: the model, its yaml's fields.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Optional

from benchmarl.models.mlp import Mlp, MlpConfig

from benchmarl_mates.option_checks import check_option


class CriticMlp(Mlp):
    """BenchMARL's ``Mlp``; ``lr`` is its optimizer's (BenchMARL hands a model every config field)."""

    def __init__(self, lr: Optional[float] = None, **kwargs):
        super().__init__(**kwargs)


@dataclass
class CriticMlpConfig(MlpConfig):
    """BenchMARL's ``MlpConfig`` and ``lr``; registered as ``critic_mlp``."""

    lr: Optional[float] = None

    def __post_init__(self):
        check_option("critic_model.lr", self.lr, "positive", optional=True)
        check_option("critic_model.num_cells", self.num_cells, "widths", example="[256, 256]")

    @staticmethod
    def associated_class():
        return CriticMlp

    @classmethod
    def get_from_yaml(cls, path: Optional[str] = None) -> "CriticMlpConfig":
        """BenchMARL's ``layers/mlp`` (or the yaml at ``path``) with ``lr`` unset."""
        mlp = MlpConfig.get_from_yaml(path)
        return cls(**{f.name: getattr(mlp, f.name) for f in dataclasses.fields(MlpConfig)})
