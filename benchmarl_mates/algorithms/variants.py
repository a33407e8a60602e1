"""MATES under every BenchMARL algorithm with a decentralised actor: one entry each.

An entry is BenchMARL's algorithm class under the one mixin
(:class:`~benchmarl_mates.algorithms.common.MatesAlgorithm`), the facts its loss needs
(:class:`~benchmarl_mates.algorithms.common.LossFacts`: which loss trains the policy and
which the critic, where the critic comes from, what the solo phase trains) and, where an
algorithm needs more, a behaviour before the mixin. From each entry this module makes
``Mates<Algorithm>`` and its config ``Mates<Algorithm>Config`` (BenchMARL's config and the
``solo`` settings node), module attributes like any class, so that configs pickle.

What each family means for MATES:

- IPPO, ISAC, IDDPG (decentralised critics): the solo critic, frozen behind its own
  adapter; Q-networks read a joint (observation, action) adapter (ISAC: one per SAC
  Q-slot, ``isac.py``); MATES trains the critic's last layer, MATES-NH does not.
- MAPPO, MASAC, MADDPG (centralised critics): the actor is MATES; the critic is BenchMARL's
  own, trained from scratch, since no solo critic ever read the team's input. Their solo
  phase is the independent algorithm's (one agent's centralised critic reads that agent).
- IQL, VDN, QMIX (discrete actions): the policy is the Q-network, the frozen solo
  Q-network behind an adapter, and MATES trains the adapter alone: the Q-network's last
  layer is the single-agent policy's own, which MATES never trains (``model.train_head=true``
  trains it: partial fine-tuning, said so at set-up). So MATES-NH is MATES there and is
  refused. QMIX's mixer trains from scratch (at ``algorithm.mixer_lr``); the solo phase is
  IQL's (one agent's value has nothing to mix).

Learning rates: every trainable group under its own setting (``learning_rates.py``);
the critic warm-up (``warmup.py``) where a competent actor meets a critic that does not
know the team yet: ISAC's solo Q-networks, the centralised critics of MAPPO, MASAC, MADDPG.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Dict, Tuple, Type

from benchmarl.algorithms import (
    Iddpg,
    IddpgConfig,
    Ippo,
    IppoConfig,
    Iql,
    IqlConfig,
    Isac,
    IsacConfig,
    Maddpg,
    MaddpgConfig,
    Mappo,
    MappoConfig,
    Masac,
    MasacConfig,
    Qmix,
    QmixConfig,
    Vdn,
    VdnConfig,
)
from benchmarl.algorithms.common import Algorithm, AlgorithmConfig

from benchmarl_mates.algorithms.common import (
    CENTRALISED_CRITIC,
    LossFacts,
    MATES_CONFIGS,
    MatesAlgorithm,
    NO_CRITIC,
    SOLO_CRITIC,
)
from benchmarl_mates.algorithms.isac import SoloQSlots
from benchmarl_mates.algorithms.learning_rates import MixerRate, TemperatureRate
from benchmarl_mates.algorithms.shared import SharedModules
from benchmarl_mates.algorithms.warmup import CriticWarmup


@dataclass(frozen=True)
class Entry:
    """One BenchMARL algorithm under MATES: its class and config, its loss facts, and the
    behaviours it needs beyond the mixin (each with its ``config_fields``, if any)."""

    algorithm: Type[Algorithm]
    config: Type[AlgorithmConfig]
    facts: LossFacts
    behaviours: Tuple[type, ...] = ()


PPO = dict(actor_loss="loss_objective", critic_loss="loss_critic")
SAC = dict(actor_loss="loss_actor", critic_loss="loss_qvalue")
DDPG = dict(actor_loss="loss_actor", critic_loss="loss_value")
Q_POLICY = dict(actor_loss="loss", critic_loss=None, critic=NO_CRITIC)

#: BenchMARL's algorithm name -> its MATES entry
ENTRIES: Dict[str, Entry] = {
    "ippo": Entry(Ippo, IppoConfig, LossFacts(**PPO, critic=SOLO_CRITIC, solo="ippo"), (SharedModules,)),
    "mappo": Entry(Mappo, MappoConfig, LossFacts(**PPO, critic=CENTRALISED_CRITIC, solo="ippo"), (CriticWarmup,)),
    "isac": Entry(Isac, IsacConfig, LossFacts(**SAC, critic=SOLO_CRITIC, solo="isac"),
                  (SoloQSlots, CriticWarmup, TemperatureRate)),
    "masac": Entry(Masac, MasacConfig, LossFacts(**SAC, critic=CENTRALISED_CRITIC, solo="isac"),
                   (CriticWarmup, TemperatureRate)),
    "iddpg": Entry(Iddpg, IddpgConfig, LossFacts(**DDPG, critic=SOLO_CRITIC, solo="iddpg")),
    "maddpg": Entry(Maddpg, MaddpgConfig, LossFacts(**DDPG, critic=CENTRALISED_CRITIC, solo="iddpg"), (CriticWarmup,)),
    "iql": Entry(Iql, IqlConfig, LossFacts(**Q_POLICY, solo="iql", policy_params="value_network_params")),
    "vdn": Entry(Vdn, VdnConfig, LossFacts(**Q_POLICY, solo="iql", policy_params="local_value_network_params")),
    "qmix": Entry(Qmix, QmixConfig, LossFacts(**Q_POLICY, solo="iql", policy_params="local_value_network_params"),
                  (MixerRate,)),
}


def _make(entry: Entry) -> Tuple[type, type]:
    """``Mates<Algorithm>`` and ``Mates<Algorithm>Config`` of ``entry``, in this module."""
    title = f"Mates{entry.algorithm.__name__}"
    algorithm = type(title, (*entry.behaviours, MatesAlgorithm, entry.algorithm), {
        "facts": entry.facts,
        "__module__": __name__,
        "__doc__": f":class:`~benchmarl.algorithms.{entry.algorithm.__name__}` for this package's models.",
    })
    fields = [
        *((f, t, field(default=d)) for b in entry.behaviours for f, t, d in getattr(b, "config_fields", ())),
        # the solo settings node (a dict, so that BenchMARL's reload can update it)
        ("solo", Dict[str, Any], field(default_factory=dict)),
    ]
    config = dataclasses.make_dataclass(
        f"{title}Config", fields, bases=(entry.config,),
        namespace={
            "associated_class": staticmethod(lambda: algorithm),
            "__doc__": f"{entry.config.__name__} and the ``solo`` settings; selects :class:`{title}`.",
        },
    )
    config.__module__ = __name__
    return algorithm, config


for _name, _entry in ENTRIES.items():
    _algorithm, _config = _make(_entry)
    globals()[_algorithm.__name__] = _algorithm
    globals()[_config.__name__] = _config
    MATES_CONFIGS[_name] = _config

#: the classes made here, e.g. ``MatesMappo`` and ``MatesMappoConfig``
__all__ = [name for c in MATES_CONFIGS.values() for name in (c.associated_class().__name__, c.__name__)]
