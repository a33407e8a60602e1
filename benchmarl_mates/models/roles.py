"""What a parameter is for, by name: every model of this package says what it holds.

A model class of this package implements ``parameter_roles()`` (``{parameter name inside
the model: role}``); accounting, the tests and ISAC's Q-slot transfer ask it instead of
matching names, and :func:`apply_roles` is the one step that freezes by them. A model that carries a solo network also lists it in
``solo_networks()`` (``[(name prefix inside the model, SoloNetwork)]``).
"""
from __future__ import annotations

from dataclasses import dataclass, MISSING
from typing import Any, Dict, List, Mapping, Optional, Tuple

from torch import nn

from benchmarl_mates.models.package_config import PackageModelConfig
from benchmarl_mates.option_checks import check_option

#: Trainable C_phi (and, for adapter-only, the adapter architecture trained alone).
ADAPTER = "adapter"
#: The frozen solo critic's last layer, trained under MATES.
VALUE_HEAD = "value_head"
#: Frozen: solo weights (or the frozen random backbone), never updated.
FROZEN = "frozen"
#: Solo weights, trained (full fine-tuning).
FINETUNED = "finetuned"
#: A head trained from scratch (adapter-only on images).
HEAD = "head"
#: A whole network trained from scratch (the expert-guided baselines' Classic networks).
NETWORK = "network"


@dataclass
class SoloBackedConfig(PackageModelConfig):
    """Base of the configs whose model holds the solo network (MATES, Solo, fine-tuning).

    ``backbone`` (the solo network's model config dict) set to ``None`` is the task's solo
    network; ``checkpoint`` set to ``None`` is the solo phase's. MATES' algorithms fill both
    in before the models are built (:meth:`needs_solo_checkpoint` says whether the solo
    phase must run). ``q_slot`` picks one Q-network of a multi-Q solo critic; ``lr`` is the
    learning rate of this model's trainable tensors (``None``: ``experiment.lr``).
    ``solo_view`` (where N_i is and the counterpart's value of it, ``models/solo_view.py``)
    is filled in by MATES' algorithms for a model that :meth:`needs_solo_view`.
    """

    backbone: Optional[Dict[str, Any]] = MISSING
    checkpoint: Optional[str] = MISSING
    random_backbone: bool = MISSING
    q_slot: Optional[int] = MISSING
    lr: Optional[float] = MISSING
    solo_view: Optional[Dict[str, Any]] = MISSING

    def needs_solo_view(self) -> bool:
        """Whether this model shows the solo network N_i as the counterpart shows it."""
        return False

    def __post_init__(self):
        check_option("model.lr", self.lr, "positive", optional=True)
        check_option("model.random_backbone", self.random_backbone, "bool")

    def needs_solo_checkpoint(self) -> bool:
        """Whether this model loads solo weights (not so for the frozen random backbone, nor
        for a solo network trained outside BenchMARL, which comes with its own)."""
        external = isinstance(self.backbone, dict) and self.backbone.get("name") == "external_network"
        return not self.random_backbone and not external

    @staticmethod
    def widens_solo_inputs() -> bool:
        """Whether a solo network trained on a narrower observation fits (fine-tuning)."""
        return False


class RoleModel:
    """Mixin of this package's models: they say what each of their parameters is for."""

    def parameter_roles(self) -> Dict[str, str]:
        """``{parameter name inside this model: role}`` for every parameter."""
        raise NotImplementedError

    def solo_networks(self) -> List[Tuple[str, Any]]:
        """``[(name prefix inside this model, SoloNetwork)]``: where solo weights go."""
        return []


def _within(path: str, parent: str) -> bool:
    return parent == "" or path == parent or path.startswith(f"{parent}.")


def role_models(module: nn.Module) -> List[Tuple[str, RoleModel]]:
    """The outermost :class:`RoleModel` s inside ``module``, with their module paths."""
    found: List[Tuple[str, RoleModel]] = []
    for path, child in module.named_modules():
        if isinstance(child, RoleModel) and not any(_within(path, p) for p, _ in found):
            found.append((path, child))
    return found


def network_roles(module: nn.Module) -> Dict[str, str]:
    """``{parameter name inside module: role}`` for the parameters of its role models."""
    return {
        f"{path}.{name}" if path else name: role
        for path, model in role_models(module)
        for name, role in model.parameter_roles().items()
    }


def loss_roles(loss: nn.Module) -> Dict[str, str]:
    """``{name in loss.named_parameters(): role}``. A loss keeps each network's parameters
    as ``<network>_params`` (TorchRL's functional copies, ISAC's expanded Q-slots included);
    their roles are those the network's models declare."""
    roles = {}
    for name, _ in loss.named_children():
        network = getattr(loss, name[: -len("_params")], None) if name.endswith("_params") else None
        if isinstance(network, nn.Module):
            roles.update({f"{name}.{key}": role for key, role in network_roles(network).items()})
    return roles


def apply_roles(module: nn.Module, roles: Mapping[str, str]) -> None:
    """The one freezing step: ``requires_grad`` of each parameter of ``module`` named in
    ``roles`` (``{name in module.named_parameters(): role}``) is False for FROZEN, True for
    every other role. Parameters without a role (BenchMARL's own models) keep theirs; one
    shared between networks (POGEMA's encoder) is set under each of its names."""
    params = dict(nn.Module.named_parameters(module, remove_duplicate=False))
    for name, role in roles.items():
        params[name].requires_grad_(role != FROZEN)
