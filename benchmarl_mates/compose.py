"""Build experiments from Hydra overrides in Python, exactly as ``python -m benchmarl.run``
composes them (same search path, same ``load_experiment_from_hydra``)."""
from __future__ import annotations

from typing import Sequence

from hydra import compose, initialize_config_module
from hydra.core.global_hydra import GlobalHydra
from omegaconf import DictConfig

from benchmarl.experiment import Experiment
from benchmarl.hydra_config import load_experiment_from_hydra

from benchmarl_mates.hydra_callbacks import check_job_task


def compose_config(overrides: Sequence[str], config_name: str = "config") -> DictConfig:
    """The job config of ``benchmarl.run <overrides>`` (with its ``hydra`` node);
    ``config_name="reproduce"``: that of a ``benchmarl_mates.reproduce.job``. Inside a
    running Hydra app of BenchMARL's conf (a reproduce job), that app's search path is used."""
    if GlobalHydra.instance().is_initialized():
        return compose(config_name=config_name, overrides=list(overrides), return_hydra_config=True)
    with initialize_config_module(version_base=None, config_module="benchmarl.conf"):
        return compose(
            config_name=config_name, overrides=list(overrides), return_hydra_config=True
        )


def experiment_from_overrides(overrides: Sequence[str], config_name: str = "config") -> Experiment:
    """The :class:`~benchmarl.experiment.Experiment` that ``benchmarl.run <overrides>`` runs
    (the solo phase, if any, runs or is reused first)."""
    cfg = compose_config(overrides, config_name)
    check_job_task(cfg)  # what benchmarl.run's Hydra job checks first
    return load_experiment_from_hydra(cfg, task_name=cfg.hydra.runtime.choices.task)
