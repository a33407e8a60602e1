"""Actor and critic that hold modules in common (the POGEMA encoder, MatesCnn's adapter).

BenchMARL builds actor and critic from two configs and gives their parameters to two Adam
optimizers (``loss_objective``, ``loss_critic``); a shared tensor there would be stepped
twice, with two optimizer states, and the second backward would see it modified in
place. So a model that lists ``shared_module_names()`` gets the actor's modules in the
critic, and the group then trains with one Adam on the sum of the actor and critic
losses (as Follower and CleanRL's PPO do): :class:`SharedModules`, IPPO's behaviour.
"""
from __future__ import annotations

from typing import Dict, Iterable, Set

from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn

from benchmarl.models.common import Model

from benchmarl_mates.algorithms.common import model_lr
from benchmarl_mates.algorithms.learning_rates import param_group, Rate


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


class SharedModules:
    """Behaviour of a MATES algorithm whose critic is built by ``get_critic`` (IPPO): the
    critic's shared modules are the actor's, and a group whose actor and critic share
    parameters trains them with one optimizer on the summed loss."""

    def __init__(self, **kwargs):
        self._shared_groups = set()
        super().__init__(**kwargs)

    def get_critic(self, group: str) -> TensorDictModule:
        critic = super().get_critic(group)
        tie_shared_modules(self.get_policy_for_loss(group), critic)
        return critic

    def _get_parameters(self, group: str, loss) -> Dict[str, Iterable]:
        parameters = super()._get_parameters(group, loss)
        # nothing to train (Solo on POGEMA's shared encoder): no optimizer, as the mixin gives
        if not parameters or not shared_parameter_ids(loss.actor_network, loss.critic_network):
            return parameters
        self._shared_groups.add(group)
        actor_loss = self.description.actor_loss
        together = {id(p): p for groups in parameters.values() for g in groups for p in g["params"]}
        rate = Rate("model.lr", model_lr(self.model_config))
        return {actor_loss: [param_group(together.values(), rate, self.experiment_config.lr)]}

    def process_loss_vals(self, group: str, loss_vals: TensorDictBase) -> TensorDictBase:
        loss_vals = super().process_loss_vals(group, loss_vals)
        actor_loss, critic_loss = self.description.actor_loss, self.description.critic_loss
        # with algorithm.critic_coef=0 torchrl computes no critic loss: the actor's is the sum
        if group in self._shared_groups and critic_loss in loss_vals.keys():
            loss_vals.set(actor_loss, loss_vals[actor_loss] + loss_vals[critic_loss])
            del loss_vals[critic_loss]
        return loss_vals
