"""MATES under every BenchMARL algorithm with a decentralised actor: one class each.

Each is BenchMARL's algorithm class under the one mixin
(:class:`~benchmarl_mates.algorithms.common.MatesAlgorithm`) with its loss's description
(``losses.py``: which loss trains the policy and which the critic, where the critic comes
from, what the solo phase trains) and, where an algorithm needs more, behaviours before
the mixin; ``Mates<Algorithm>Config`` is BenchMARL's config with their fields and the
``solo`` settings node (``algorithms/classes.py``, the one way classes are made here).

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
from benchmarl_mates.algorithms.classes import algorithm_classes
from benchmarl_mates.algorithms.common import MATES_CONFIGS, MatesAlgorithm
from benchmarl_mates.algorithms.isac import SoloQSlots
from benchmarl_mates.algorithms.learning_rates import MixerRate, TemperatureRate
from benchmarl_mates.algorithms.shared import SharedModules
from benchmarl_mates.algorithms.warmup import CriticWarmup
from benchmarl_mates.losses import DESCRIPTIONS


def _mates(name, algorithm, config, *behaviours):
    """``Mates<Algorithm>`` and its config, for BenchMARL's algorithm ``name``."""
    return algorithm_classes(
        f"Mates{algorithm.__name__}", (*behaviours, MatesAlgorithm, algorithm), config, __name__,
        f":class:`~benchmarl.algorithms.{algorithm.__name__}` for this package's models.",
        description=DESCRIPTIONS[name], nodes=("solo",))


MatesIppo, MatesIppoConfig = _mates("ippo", Ippo, IppoConfig, SharedModules)
MatesMappo, MatesMappoConfig = _mates("mappo", Mappo, MappoConfig, CriticWarmup)
MatesIsac, MatesIsacConfig = _mates("isac", Isac, IsacConfig, SoloQSlots, CriticWarmup, TemperatureRate)
MatesMasac, MatesMasacConfig = _mates("masac", Masac, MasacConfig, CriticWarmup, TemperatureRate)
MatesIddpg, MatesIddpgConfig = _mates("iddpg", Iddpg, IddpgConfig)
MatesMaddpg, MatesMaddpgConfig = _mates("maddpg", Maddpg, MaddpgConfig, CriticWarmup)
MatesIql, MatesIqlConfig = _mates("iql", Iql, IqlConfig)
MatesVdn, MatesVdnConfig = _mates("vdn", Vdn, VdnConfig)
MatesQmix, MatesQmixConfig = _mates("qmix", Qmix, QmixConfig, MixerRate)

MATES_CONFIGS.update(
    ippo=MatesIppoConfig, mappo=MatesMappoConfig, isac=MatesIsacConfig, masac=MatesMasacConfig,
    iddpg=MatesIddpgConfig, maddpg=MatesMaddpgConfig, iql=MatesIqlConfig, vdn=MatesVdnConfig, qmix=MatesQmixConfig,
)
