"""FrozenBackbone: any BenchMARL model, loaded from the solo checkpoint and frozen.

Shapes: the wrapped model's own (e.g. ``(*batch, n_agents, d) -> (*batch, n_agents, out)``).
Frozen: every parameter (``requires_grad=False``, so MATES' algorithms keep it out of the
optimizers); with ``train_head`` the last layer stays trainable (MATES' critic value head).
Gradients still flow through the frozen computation to whatever produced its input.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Dict, Iterable, List, Optional

from tensordict import TensorDictBase
from torch import nn

from benchmarl.models import model_config_registry
from benchmarl.models.common import Model, ModelConfig, parse_model_config

from benchmarl_mates.transfer.weights import load_solo_weights


def model_config_from_dict(config: Dict[str, Any]) -> ModelConfig:
    """Builds a registered BenchMARL ``ModelConfig`` from its yaml/dict form (with ``name``)."""
    config = dict(config)
    name = config.get("name")
    if name not in model_config_registry:
        raise ValueError(
            f"Backbone model '{name}' is not in BenchMARL's model registry "
            f"({sorted(model_config_registry)})."
        )
    return model_config_registry[name](**parse_model_config(config))


def last_layer_names(names: Iterable[str]) -> List[str]:
    """The names, among parameter ``names`` in module order, of the last layer's
    parameters (those sharing the last name's prefix)."""
    names = list(names)
    prefix = names[-1].rsplit(".", 1)[0]
    return [name for name in names if name.rsplit(".", 1)[0] == prefix]


def head_parameter_names(module: nn.Module) -> List[str]:
    """Names of the last layer's parameters of ``module``."""
    return last_layer_names(name for name, _ in module.named_parameters())


class FrozenBackbone(Model):
    """A frozen BenchMARL model: ``backbone`` (a model config dict) built for these specs,
    its weights copied from ``checkpoint`` (a BenchMARL solo checkpoint), then frozen.

    Args:
        backbone (dict): the solo network's model config, e.g. BenchMARL's ``layers/mlp``.
        checkpoint (str): the solo experiment's checkpoint; the actor is read for policies,
            the critic for critics (``is_critic``).
        train_head (bool): keep the last layer trainable (the value head of MATES).
        random_backbone (bool): ablation only: keep the random initialisation instead of
            loading a checkpoint (must be asked for explicitly).
        q_slot (int, optional): which Q-network of a multi-Q solo critic to load.
    """

    def __init__(
        self,
        backbone: Dict[str, Any],
        checkpoint: Optional[str],
        train_head: bool,
        random_backbone: bool = False,
        q_slot: Optional[int] = None,
        **kwargs,
    ):
        super().__init__(**kwargs)
        config = model_config_from_dict(backbone)
        config.is_critic = self.is_critic
        self.model = config.get_model(
            input_spec=self.input_spec,
            output_spec=self.output_spec,
            agent_group=self.agent_group,
            input_has_agent_dim=self.input_has_agent_dim,
            n_agents=self.n_agents,
            centralised=self.centralised,
            share_params=self.share_params,
            device=self.device,
            action_spec=self.action_spec,
            model_index=self.model_index,
        )
        self.in_keys = self.model.in_keys
        self.out_keys = self.model.out_keys
        if checkpoint is not None:
            load_solo_weights(
                self.model,
                checkpoint,
                group=self.agent_group,
                network="critic" if self.is_critic else "actor",
                slot=q_slot,
            )
        elif not random_backbone:
            raise ValueError(
                f"FrozenBackbone for group '{self.agent_group}' "
                f"({'critic' if self.is_critic else 'actor'}) has no solo checkpoint. "
                "Set solo.checkpoint (Hydra) / checkpoint (Python) to the solo experiment's "
                "checkpoint, or leave it to the automatic solo phase; random_backbone=True "
                "is only for the frozen-random-backbone ablation."
            )
        self.model.requires_grad_(False)
        head = head_parameter_names(self.model) if train_head else []
        for name, param in self.model.named_parameters():
            if name in head:
                param.requires_grad_(True)

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self.model(tensordict)


@dataclass
class FrozenBackboneConfig(ModelConfig):
    """Config of :class:`FrozenBackbone` (the Solo baseline and the random-backbone ablation)."""

    backbone: Dict[str, Any] = MISSING
    checkpoint: Optional[str] = None
    train_head: bool = False
    random_backbone: bool = False
    q_slot: Optional[int] = None

    @staticmethod
    def associated_class():
        return FrozenBackbone
