"""The solo phase: the algorithm trained alone on the task's single-agent counterpart, the
first line of MATES' Algorithm 1 (pi_solo <- RL-Train(G_solo)), as a prerequisite run.

MATES' algorithms run it when they are built (``algorithms/common.py``), before any model
is: so under ``python -m benchmarl.run`` it starts where its errors surface as themselves.
The ``solo`` node (:class:`SoloSettings`) says how: a given checkpoint, or the phase's
own experiment overrides, cache folder and a forced retrain.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Optional

from benchmarl.algorithms.common import AlgorithmConfig
from benchmarl.experiment import ExperimentConfig

from benchmarl_mates.prerequisites.run import default_cache_dir, PrerequisiteRun
from benchmarl_mates.tasks.registry import profile_of


@dataclass
class SoloSettings:
    """``solo.*``: where the solo checkpoint comes from.

    Args:
        checkpoint: a BenchMARL checkpoint of the solo experiment (``None``: train the solo
            phase, or reuse it from the cache).
        experiment: experiment fields that differ for the solo phase (e.g. frames).
        cache_dir: the cache (``None``: ``$BENCHMARL_MATES_CACHE`` or
            ``~/.cache/benchmarl_mates``).
        retrain: train the solo phase again even if it is cached.
    """

    checkpoint: Optional[str] = None
    experiment: Dict[str, Any] = field(default_factory=dict)
    cache_dir: Optional[str] = None
    retrain: bool = False


def solo_phase(
    task_name: str,
    task_config: Dict[str, Any],
    algorithm_config: AlgorithmConfig,
    actor: Dict[str, Any],
    critic: Dict[str, Any],
    experiment_config: ExperimentConfig,
    seed: int,
    settings: SoloSettings,
) -> PrerequisiteRun:
    """The solo phase of a multi-agent run on ``task_name`` (configured by ``task_config``)
    whose solo actor and critic are the model config dicts ``actor`` and ``critic``."""
    fields = {f.name for f in dataclasses.fields(experiment_config)}
    unknown = sorted(set(settings.experiment) - fields)
    if unknown:
        raise ValueError(
            f"solo.experiment has unknown experiment fields {unknown}: use fields of "
            "BenchMARL's experiment config (e.g. +solo.experiment.max_n_frames=600000)."
        )
    return PrerequisiteRun(
        kind="solo",
        task_name=task_name,
        task_config=profile_of(task_name).counterpart(dict(task_config)),
        algorithm_config=algorithm_config,
        actor=actor,
        critic=critic,
        experiment_config=dataclasses.replace(experiment_config, **settings.experiment),
        seed=seed,
        cache_dir=(
            default_cache_dir()
            if settings.cache_dir is None
            else Path(settings.cache_dir).expanduser()
        ),
        retrain=settings.retrain,
    )
