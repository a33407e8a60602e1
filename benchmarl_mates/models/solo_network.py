"""The solo network inside a multi-agent model: built from its BenchMARL model config and
loaded from the solo checkpoint. :class:`FrozenBackbone` freezes it (MATES, Solo, the
frozen random backbone); :class:`FineTuned` trains all of it (full fine-tuning).

Shapes: the wrapped model's own (e.g. ``(*batch, n_agents, d) -> (*batch, n_agents, out)``).
Frozen tensors have ``requires_grad=False``, so MATES' algorithms keep them out of the
optimizers; gradients still flow through them to whatever produced their input.
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Dict, Iterable, List, Optional, Tuple

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models import model_config_registry
from benchmarl.models.common import Model, ModelConfig, parse_model_config

from benchmarl_mates.checkpoints import checkpoint_description, CheckpointError, copy_tensors, network_state
from benchmarl_mates.losses import family_name
from benchmarl_mates.models.external_network import EXTERNAL, ExternalNetworkConfig
from benchmarl_mates.models.roles import apply_roles, FINETUNED, FROZEN, NETWORK, RoleModel, SoloBackedConfig, VALUE_HEAD
from benchmarl_mates.models.solo_view import key_name, solo_view_for
from benchmarl_mates.option_checks import check_options


def model_config_from_dict(config: Dict[str, Any]) -> ModelConfig:
    """Builds a registered BenchMARL ``ModelConfig`` from its yaml/dict form (with ``name``),
    or the config of a solo network trained outside BenchMARL (``name: external_network``)."""
    config = dict(config)
    name = config.get("name")
    if name == EXTERNAL:
        return ExternalNetworkConfig(**{k: v for k, v in config.items() if k != "name"})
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


def refuse_training_a_script(model: nn.Module, what: str, fix: str) -> None:
    """Refuses to train ``what`` of a TorchScript solo network: the script computes with its
    own references to its weights, which the loss's functional copies never reach."""
    if getattr(model, "scripted", False):
        raise ValueError(
            f"{model.setting}={model.source} is a TorchScript module, which computes with its own references to its "
            f"weights, so {what} cannot train: give it as a factory package.module:function returning the module, "
            f"or {fix}.")


def head_parameter_names(model: nn.Module) -> List[str]:
    """Names of the last layer's parameters of ``model`` (a TorchScript one is refused)."""
    refuse_training_a_script(model, "its last layer (the value head MATES trains)",
                             "use model=mates_nh (the head stays frozen)")
    return last_layer_names([name for name, _ in model.named_parameters()])


class SoloNetwork(RoleModel, Model):
    """``backbone`` (a model config dict) built for these specs as ``self.model``, its
    weights copied from ``checkpoint`` (a BenchMARL solo checkpoint).

    Args:
        backbone (dict): the solo network's model config, e.g. BenchMARL's ``layers/mlp``.
        checkpoint (str): the solo experiment's checkpoint; the actor is read for policies,
            the critic for critics.
        random_backbone (bool): keep the random initialisation instead (the frozen random
            backbone ablation; must be asked for, never a fallback).
        q_slot (int, optional): which Q-network of a multi-Q solo critic to load.
        lr (float, optional): read by MATES' algorithms, not by the model.
        solo_view (dict, optional): N_i replaced by the counterpart's value before the
            network (``models/solo_view.py``; the Solo baseline); ``None``: inputs as they are.
    """

    #: Accept a solo first layer narrower than this model's input (full fine-tuning).
    widen_inputs = False

    def __init__(
        self,
        backbone: Optional[Dict[str, Any]],
        checkpoint: Optional[str],
        random_backbone: bool,
        q_slot: Optional[int],
        lr: Optional[float],
        solo_view: Optional[Dict[str, Any]],
        **kwargs,
    ):
        super().__init__(**kwargs)
        role = "critic" if self.is_critic else "actor"
        if backbone is None:
            raise ValueError(
                f"{type(self).__name__} for group '{self.agent_group}' ({role}) has no "
                "backbone: this package's algorithm configs (benchmarl_mates.algorithms.variants, "
                "e.g. MatesMappoConfig; chosen by model=<method> under every BenchMARL "
                "algorithm) fill in the task's solo network and checkpoint. With BenchMARL's "
                "own algorithm config set model.backbone and model.checkpoint yourself."
            )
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
        self.view_key, self.view = None, None
        if solo_view is not None:
            (self.view_key,) = [k for k in self.in_keys if key_name(k) == solo_view["key"]]
            size = self.input_spec[self.view_key].shape[-1]
            self.view = solo_view_for(solo_view, [self.view_key], [size], self.device)
        self.checkpoint = checkpoint
        # the weights of a network that brings its own (an outside module), as built: what a
        # loss that re-samples its copies (SAC's Q-slots) gets back (write_solo_weights)
        self.carried = None
        if checkpoint is not None:
            self.load_solo(self.model.named_parameters(), slot=q_slot)
        elif getattr(self.model, "carries_weights", False):
            self.carried = {n: p.detach().clone() for n, p in self.model.named_parameters()}
        elif not random_backbone:
            raise ValueError(
                f"{type(self).__name__} for group '{self.agent_group}' ({role}) has no solo "
                "checkpoint. Set solo.checkpoint (Hydra) / checkpoint (Python) to the solo "
                "experiment's checkpoint, or use this package's algorithm configs (model=<method> "
                "chooses them; in Python e.g. MatesIppoConfig), which run the solo phase; "
                "random_backbone=True is only for the frozen-random-backbone ablation."
            )

    @torch.no_grad()
    def write_solo_weights(self, named_params: Iterable[Tuple[str, torch.Tensor]], slot: Optional[int] = None) -> None:
        """Writes the solo weights into ``named_params`` (names as inside ``self.model``; e.g.
        a loss's copy of them), whatever their source: the solo checkpoint (its Q-network
        ``slot``), or the weights an outside network came with; a random backbone keeps
        what ``named_params`` hold."""
        if self.checkpoint is not None:
            self.load_solo(named_params, slot=slot)
        elif self.carried is not None:
            copy_tensors(named_params, self.carried, where=f"the solo network {self.model.source}")

    def load_solo(
        self, named_params: Iterable[Tuple[str, torch.Tensor]], slot: Optional[int] = None
    ) -> None:
        """Copies the solo network (Q-network ``slot``) into ``named_params`` (names as
        inside ``self.model``), with this model's checks (see ``checkpoints.copy_tensors``)."""
        network = "critic" if self.is_critic else "actor"
        self._check_network_kind()
        copy_tensors(
            named_params,
            network_state(self.checkpoint, self.agent_group, network, slot),
            where=f"the solo {network} in {self.checkpoint}",
            widen_input_sizes=(
                [self.input_spec[key].shape[-1] for key in self.in_keys]
                if self.widen_inputs
                else None
            ),
        )

    def _check_network_kind(self) -> None:
        """Refuses a checkpoint whose network of this role is of another kind than this
        model, by the checkpoint's own loss (``losses.py``): a Q-value policy reads a
        Q-learning loss's Q-network, any other policy an actor; a Q-network critic
        (continuous Q(o, a) reads the action; discrete SAC's Q(o, .) writes one value per
        action) a SAC or DDPG loss's Q-networks, a state-value critic PPO's."""
        family = checkpoint_description(self.checkpoint, self.agent_group).family
        q_network = any(key[-1] == "action" for key in self.in_keys if isinstance(key, tuple)) or any(
            key_name(key) == "action_value" for key in self.out_keys)
        if not self.is_critic:
            if q_network == (family == "q"):
                return
            raise CheckpointError(
                f"The solo policy in {self.checkpoint}: the checkpoint was written by a {family_name(family)} loss, "
                f"but this run's policy is {'a Q-network' if q_network else 'an actor'}: train the solo phase with "
                "this run's algorithm (leave solo.checkpoint and model.checkpoint unset), or point model.checkpoint "
                "at a checkpoint of this run's algorithm family.")
        if family != "q" and q_network == (family in ("sac", "ddpg")):
            return
        held = "no critic (its policy is the Q-network)" if family == "q" else (
            "Q-networks" if family in ("sac", "ddpg") else "a state-value network")
        raise CheckpointError(
            f"The solo critic in {self.checkpoint}: the checkpoint was written by a {family_name(family)} loss and "
            f"holds {held}, but this run's critic is {'a Q-network' if q_network else 'a state-value network'}: "
            "train the solo phase with this run's algorithm (leave solo.checkpoint and critic_model.checkpoint unset)."
        )

    def solo_networks(self) -> List[Tuple[str, "SoloNetwork"]]:
        return [("", self)]

    def shared_module_names(self) -> List[str]:
        """What the solo network shares between actor and critic (POGEMA: its encoder)."""
        inner = getattr(self.model, "shared_module_names", None)
        return [f"model.{name}" for name in inner()] if inner is not None else []

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.view is None:
            return self.model(tensordict)
        solo_input = tensordict.select(*self.in_keys)  # new structure, same tensors
        solo_input.set(self.view_key, self.view(solo_input.get(self.view_key)))
        tensordict.set(self.out_key, self.model(solo_input).get(self.out_key))
        return tensordict


class FrozenBackbone(SoloNetwork):
    """The solo network, frozen; with ``train_head`` its last layer (MATES' value head)
    stays trainable.

    Args:
        train_head (bool): keep the last layer trainable.
        mask_neighbours (bool): read by MATES' algorithms, which then fill in ``solo_view``
            (the paper's Solo: no access to neighbour information).
        **kwargs: see :class:`SoloNetwork`.
    """

    def __init__(self, train_head: bool, mask_neighbours: bool = False, **kwargs):
        super().__init__(**kwargs)
        self.head = head_parameter_names(self.model) if train_head else []
        apply_roles(self, self.parameter_roles())  # frozen also under BenchMARL's own algorithms
        self.train(self.training)

    def train(self, mode: bool = True) -> "FrozenBackbone":
        """``mode`` for this model; the solo network stays in eval mode (a frozen function:
        no dropout, no batch statistics, buffers unchanged)."""
        super().train(mode)
        self.model.train(False)
        return self

    def parameter_roles(self) -> Dict[str, str]:
        return {
            f"model.{name}": VALUE_HEAD if name in self.head else FROZEN
            for name, _ in self.model.named_parameters()
        }


class FineTuned(SoloNetwork):
    """The solo network, all of it trainable from the solo weights (full fine-tuning); with
    ``random_backbone`` from a random initialisation (the Classic MARL network of the
    expert-guided baselines).

    Where the multi-agent observation is wider than the solo one, the first layer gets
    zero columns for the new trailing features (``checkpoints.widened_columns``), so the
    network computes the solo function at the start.
    """

    widen_inputs = True

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        refuse_training_a_script(self.model, "it", "use model=mates (the solo network stays frozen)")

    def parameter_roles(self) -> Dict[str, str]:
        trained = self.checkpoint is not None or getattr(self.model, "carries_weights", False)
        role = FINETUNED if trained else NETWORK
        return {f"model.{name}": role for name, _ in self.model.named_parameters()}


@dataclass
class FrozenBackboneConfig(SoloBackedConfig):
    """Config of :class:`FrozenBackbone` (``model=solo``; the random policy's critic);
    yaml: ``conf/model/layers/frozen_backbone.yaml``."""

    registry_name = "frozen_backbone"
    train_head: bool = MISSING
    mask_neighbours: bool = MISSING

    def needs_solo_view(self) -> bool:
        return self.mask_neighbours

    def __post_init__(self):
        super().__post_init__()
        check_options("model", vars(self), {"train_head": "bool", "mask_neighbours": "bool"})

    @staticmethod
    def associated_class():
        return FrozenBackbone


@dataclass
class FineTuneConfig(SoloBackedConfig):
    """Config of :class:`FineTuned` (``model=finetune``); yaml:
    ``conf/model/layers/finetune.yaml``."""

    registry_name = "finetune"

    @staticmethod
    def widens_solo_inputs() -> bool:
        return True

    @staticmethod
    def associated_class():
        return FineTuned
