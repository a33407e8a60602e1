"""Build experiments from Hydra overrides in Python, exactly as ``python -m benchmarl.run``
composes them (same search path, same ``load_experiment_from_hydra``)."""
from __future__ import annotations

from typing import Sequence

from hydra import compose, initialize_config_module
from omegaconf import DictConfig

from benchmarl.experiment import Experiment
from benchmarl.hydra_config import load_experiment_from_hydra

from benchmarl_mates.hydra_callbacks import check_job_task


def compose_config(overrides: Sequence[str]) -> DictConfig:
    """The job config of ``benchmarl.run <overrides>`` (with its ``hydra`` node)."""
    with initialize_config_module(version_base=None, config_module="benchmarl.conf"):
        return compose(
            config_name="config", overrides=list(overrides), return_hydra_config=True
        )


def experiment_from_overrides(overrides: Sequence[str]) -> Experiment:
    """The :class:`~benchmarl.experiment.Experiment` that ``benchmarl.run <overrides>`` runs
    (the solo phase, if any, runs or is reused first)."""
    cfg = compose_config(overrides)
    check_job_task(cfg)  # what benchmarl.run's Hydra job checks first
    return load_experiment_from_hydra(cfg, task_name=cfg.hydra.runtime.choices.task)
