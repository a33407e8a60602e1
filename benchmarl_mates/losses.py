"""What each BenchMARL algorithm's loss holds, said once per algorithm: one
:class:`LossDescription` each in :data:`DESCRIPTIONS`.

Every reader takes its facts from here: checkpoint reading and the family check (which
networks a checkpoint holds, by its own contents), the weights' fill of a built loss (every
Q-slot, every target copy), parameter accounting (the temperature), the critic warm-up and
the learning rates (the loss names), the evaluator (where the policy lives) and the MATES
algorithms (where their critic comes from, which algorithm trains their solo phase).
Adding an algorithm is writing its description.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, Optional, Tuple

#: where the critic of a MATES algorithm comes from (``LossDescription.critic``)
SOLO_CRITIC = "solo"  # decentralised: the solo critic, frozen behind its own adapters
CENTRALISED_CRITIC = "centralised"  # BenchMARL's own, from scratch: no solo critic read its input
NO_CRITIC = "none"  # the policy is the Q-network (a mixer, if any, trains from scratch)


@dataclass(frozen=True)
class Network:
    """One network of a loss, as TorchRL keeps it.

    Args:
        module: the loss attribute holding the module (e.g. ``qvalue_network``).
        params: the attribute of its functional parameter copy, the one training reads and
            the state dict's key prefix (e.g. ``qvalue_network_params``).
        target: the attribute of its target copy, if the loss keeps one.
        slots: the loss attribute giving how many copies are stacked on a leading dim
            (SAC's ``num_qvalue_nets``), if any; TorchRL re-samples each stacked copy.
    """

    module: str
    params: str
    target: Optional[str] = None
    slots: Optional[str] = None

    @property
    def prefix(self) -> str:
        """Its tensors' key prefix in a checkpoint's ``loss_<group>`` state dict."""
        return f"{self.params}."


@dataclass(frozen=True)
class Family:
    """A family of losses, as a checkpoint's contents tell it apart: its name in messages and
    what its networks are."""

    name: str
    holds: str


#: the loss families (``LossDescription.family``)
FAMILIES: Dict[str, Family] = {
    "ppo": Family("PPO", "a stochastic actor, logits or loc and scale, beside a state-value critic"),
    "sac": Family("SAC", "a stochastic actor beside Q-networks and a temperature"),
    "ddpg": Family("DDPG", "a deterministic actor beside a Q-network"),
    "q": Family("Q-learning", "the policy is a Q-network, one value per action"),
}


@dataclass(frozen=True)
class Temperature:
    """SAC's entropy temperature: its loss and its parameter's name."""

    loss: str
    parameter: str


@dataclass(frozen=True)
class LossDescription:
    """What MATES needs of one BenchMARL algorithm's loss.

    Args:
        family: a key of :data:`FAMILIES`: what a checkpoint of this loss holds.
        actor_loss: BenchMARL's name of the optimizer that trains the policy (at ``model.lr``).
        critic_loss: the critic's (at ``critic_model.lr``); ``None`` where the policy is the
            Q-network.
        critic: :data:`SOLO_CRITIC`, :data:`CENTRALISED_CRITIC` or :data:`NO_CRITIC`.
        solo: the algorithm of the solo phase: this one with one agent, named as the
            independent algorithm it then is (a centralised critic of one agent reads that
            agent alone; a mixer of one agent's value has nothing to factorise), so its
            solo runs are that algorithm's, cached once.
        policy: the policy's network (the Q-network where the policy is one).
        critic_network: the critic's network, if the loss has one.
        temperature: SAC's temperature, if the loss has one.
    """

    family: str
    actor_loss: str
    critic_loss: Optional[str]
    critic: str
    solo: str
    policy: Network
    critic_network: Optional[Network] = None
    temperature: Optional[Temperature] = None

    @property
    def networks(self) -> Tuple[Network, ...]:
        """The loss's networks that a solo network can be in: policy, then critic."""
        return (self.policy,) if self.critic_network is None else (self.policy, self.critic_network)


_ACTOR = Network("actor_network", "actor_network_params")
_PPO = dict(family="ppo", actor_loss="loss_objective", critic_loss="loss_critic", solo="ippo", policy=_ACTOR,
            critic_network=Network("critic_network", "critic_network_params"))
_SAC = dict(family="sac", actor_loss="loss_actor", critic_loss="loss_qvalue", solo="isac", policy=_ACTOR,
            critic_network=Network("qvalue_network", "qvalue_network_params", "target_qvalue_network_params",
                                   slots="num_qvalue_nets"),
            temperature=Temperature("loss_alpha", "log_alpha"))
_DDPG = dict(family="ddpg", actor_loss="loss_actor", critic_loss="loss_value", solo="iddpg",
             policy=Network("actor_network", "actor_network_params", "target_actor_network_params"),
             critic_network=Network("value_network", "value_network_params", "target_value_network_params"))
_Q = dict(family="q", actor_loss="loss", critic_loss=None, critic=NO_CRITIC, solo="iql")
_MIXED_Q = Network("local_value_network", "local_value_network_params", "target_local_value_network_params")

#: BenchMARL's algorithm name -> what its loss holds
DESCRIPTIONS: Dict[str, LossDescription] = {
    "ippo": LossDescription(**_PPO, critic=SOLO_CRITIC),
    "mappo": LossDescription(**_PPO, critic=CENTRALISED_CRITIC),
    "isac": LossDescription(**_SAC, critic=SOLO_CRITIC),
    "masac": LossDescription(**_SAC, critic=CENTRALISED_CRITIC),
    "iddpg": LossDescription(**_DDPG, critic=SOLO_CRITIC),
    "maddpg": LossDescription(**_DDPG, critic=CENTRALISED_CRITIC),
    "iql": LossDescription(**_Q, policy=Network("value_network", "value_network_params",
                                                "target_value_network_params")),
    "vdn": LossDescription(**_Q, policy=_MIXED_Q),
    "qmix": LossDescription(**_Q, policy=_MIXED_Q),
}

#: the temperature parameters' names (the accounting's own role for them)
TEMPERATURE_PARAMETERS = frozenset(d.temperature.parameter for d in DESCRIPTIONS.values() if d.temperature)


def family_name(family: str) -> str:
    """``family`` in messages: its name, its algorithms and what its networks are."""
    algorithms = ", ".join(name.upper() for name, d in DESCRIPTIONS.items() if d.family == family)
    return f"{FAMILIES[family].name} ({algorithms}: {FAMILIES[family].holds})"


def held_description(keys: Iterable[str]) -> Optional[LossDescription]:
    """The description of the loss whose state dict has ``keys``, by the networks (and
    temperature) it holds: the one that holds the most of its own, all of them present;
    ``None`` if none fits. Algorithms of one family hold the same networks, so the family
    and the networks' prefixes are what the answer tells."""
    keys = list(keys)

    def holds(prefix: str) -> bool:
        return any(k.startswith(prefix) for k in keys)

    def parts(d: LossDescription):
        return [*(n.prefix for n in d.networks), *((d.temperature.parameter,) if d.temperature else ())]

    fitting = [d for d in DESCRIPTIONS.values() if all(holds(p) for p in parts(d))]
    return max(fitting, key=lambda d: len(parts(d)), default=None)
