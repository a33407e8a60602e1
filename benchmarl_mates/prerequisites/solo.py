"""The solo phase: the algorithm trained alone on the task's single-agent counterpart, the
first line of MATES' Algorithm 1 (pi_solo <- RL-Train(G_solo)), as a prerequisite run.

MATES' algorithms run it when they are built (``algorithms/common.py``), before any model
is: so under ``python -m benchmarl.run`` it starts where its errors surface as themselves.
The ``solo`` node (:class:`~benchmarl_mates.prerequisites.settings.RunSettings`) says how:
a given checkpoint, or the phase's own experiment overrides, cache folder and a forced retrain.
"""
from __future__ import annotations

from typing import Any, Dict

from benchmarl.algorithms.common import AlgorithmConfig
from benchmarl.experiment import ExperimentConfig

from benchmarl_mates.prerequisites.run import PrerequisiteRun
from benchmarl_mates.prerequisites.settings import configured_run, RunSettings
from benchmarl_mates.tasks.registry import profile_of


def solo_phase(
    task_name: str,
    task_config: Dict[str, Any],
    algorithm_config: AlgorithmConfig,
    actor: Dict[str, Any],
    critic: Dict[str, Any],
    experiment_config: ExperimentConfig,
    seed: int,
    settings: RunSettings,
) -> PrerequisiteRun:
    """The solo phase of a multi-agent run on ``task_name`` (configured by ``task_config``)
    whose solo actor and critic are the model config dicts ``actor`` and ``critic``."""
    return configured_run(
        "solo",
        settings,
        task_name=task_name,
        task_config=profile_of(task_name).counterpart(dict(task_config)),
        algorithm_config=algorithm_config,
        actor=actor,
        critic=critic,
        experiment_config=experiment_config,
        seed=seed,
    )
