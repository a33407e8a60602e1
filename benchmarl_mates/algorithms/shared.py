"""Actor and critic that hold modules in common (the POGEMA encoder, MatesCnn's adapter).

BenchMARL builds actor and critic from two configs and gives their parameters to two Adam
optimizers (``loss_objective``, ``loss_critic``); a shared tensor there would be stepped
twice, with two optimizer states, and the second backward would see it modified in
place. So a model that lists ``shared_module_names()`` gets the actor's modules in the
critic, and the group then trains with one Adam on the sum of the actor and critic
losses (as Follower and CleanRL's PPO do).
"""
from __future__ import annotations

from typing import Set

from torch import nn

from benchmarl.models.common import Model


def outer_model(module: nn.Module) -> Model:
    """The outermost BenchMARL model inside ``module`` (e.g. a ProbabilisticActor)."""
    return next(m for m in module.modules() if isinstance(m, Model))


def tie_shared_modules(actor: nn.Module, critic: Model) -> None:
    """Replaces the critic's shared submodules with the actor's (same objects), where the
    actor has them (the random policy's actor has no encoder to share)."""
    names = getattr(critic, "shared_module_names", None)
    if names is None:
        return
    actor_modules = dict(outer_model(actor).named_modules())
    for name in names():
        if name in actor_modules:
            critic.set_submodule(name, actor_modules[name])


def shared_parameter_ids(*modules: nn.Module) -> Set[int]:
    """Ids of the parameters found in every one of ``modules``."""
    ids = [{id(p) for p in m.parameters()} for m in modules]
    return set.intersection(*ids)
