"""``${mates_solo_checkpoint:}``: the Hydra resolver behind ``solo.checkpoint``.

``benchmarl.run`` passes no callbacks, so the solo phase starts where BenchMARL first
resolves the MATES model config (``load_model_config_from_hydra``), before the
multi-agent experiment is built. It reads the whole job config (``_root_``): task,
algorithm, experiment, seed, both models' backbones and the ``solo`` node's overrides.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Dict

from omegaconf import DictConfig, OmegaConf

from benchmarl.environments import _task_class_registry
from benchmarl.experiment import ExperimentConfig

from benchmarl_mates.algorithms import MATES_ALGORITHMS
from benchmarl_mates.transfer.solo import default_cache_dir, SoloPhase

RESOLVER = "mates_solo_checkpoint"


def task_name_of(task: DictConfig) -> str:
    """``env/task`` of a composed task node: from its schema, or, where the schema was lost
    (``benchmarl.evaluate`` reloads plain dicts), the one schema with exactly its fields."""
    schema = OmegaConf.get_type(task)
    names = [n for n, c in _task_class_registry.items() if c is schema]
    if not names:
        fields = set(task.keys())
        names = [
            n
            for n, c in _task_class_registry.items()
            if {f.name for f in dataclasses.fields(c)} == fields
        ]
    if len(names) == 1:
        return names[0].replace("_", "/", 1)
    raise ValueError(
        f"Cannot tell which task the config {OmegaConf.to_container(task)} is (it has no "
        "registered schema), so its single-agent counterpart is unknown: pass "
        "solo.checkpoint=<path to the solo experiment's checkpoint>."
    )


def _backbone(model: DictConfig) -> Dict[str, Any]:
    """The solo network of a MATES model (its backbone), or a plain model as it is."""
    node = model.backbone if "backbone" in model else model
    # a resolver (``${mates_backbone:}``) hands back a plain dict
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else dict(node)


def solo_phase_from_hydra(root: DictConfig) -> SoloPhase:
    # Built from plain dicts: BenchMARL's reload (benchmarl.evaluate) drops the schemas.
    experiment = ExperimentConfig(**OmegaConf.to_container(root.experiment, resolve=True))
    algorithm = MATES_ALGORITHMS[root.solo.algorithm](
        **OmegaConf.to_container(root.algorithm, resolve=True)
    )
    overrides = OmegaConf.to_container(root.solo.experiment, resolve=True)
    unknown = set(overrides) - {f.name for f in dataclasses.fields(experiment)}
    if unknown:
        raise ValueError(f"solo.experiment has unknown experiment fields {sorted(unknown)}")
    return SoloPhase(
        task_name=task_name_of(root.task),
        task_config=OmegaConf.to_container(root.task, resolve=True),
        algorithm_config=algorithm,
        actor=_backbone(root.model),
        critic=_backbone(root.critic_model),
        experiment_config=dataclasses.replace(experiment, **overrides),
        seed=root.seed,
        cache_dir=(
            default_cache_dir()
            if root.solo.cache_dir is None
            else Path(root.solo.cache_dir).expanduser()
        ),
    )


def solo_checkpoint_resolver(*, _root_: DictConfig) -> str:
    return str(solo_phase_from_hydra(_root_).checkpoint())


def register_resolver() -> None:
    if not OmegaConf.has_resolver(RESOLVER):
        OmegaConf.register_new_resolver(RESOLVER, solo_checkpoint_resolver)
