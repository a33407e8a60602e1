"""The solo phase: train (once) the plain algorithm on the task's single-agent counterpart.

A solo run is cached under a key made of everything that determines its weights (task,
counterpart config, algorithm, backbone models, seed, training settings incl. frames) and
reused by every later run with the same key. Under Hydra it is triggered by resolving
``solo.checkpoint`` (the ``${mates_solo_checkpoint:}`` resolver), before BenchMARL builds
the multi-agent experiment.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any, Dict, Optional

from benchmarl.algorithms import algorithm_config_registry
from benchmarl.algorithms.common import AlgorithmConfig
from benchmarl.environments import task_config_registry
from benchmarl.experiment import Experiment, ExperimentConfig

from benchmarl_mates.models.frozen import model_config_from_dict
from benchmarl_mates.transfer.counterpart import single_agent_counterpart

#: Experiment fields that change where and how a run is logged, not its weights.
_NOT_IN_KEY = {
    "save_folder", "restore_file", "restore_map_location", "loggers", "render",
    "create_json", "project_name", "wandb_extra_kwargs", "checkpoint_interval",
    "checkpoint_at_end", "keep_checkpoints_num", "exclude_buffer_from_checkpoint",
    "evaluation", "evaluation_interval", "evaluation_episodes",
    "evaluation_deterministic_actions", "evaluation_static",
}
_MANIFEST = "solo.json"


def default_cache_dir() -> Path:
    """``$BENCHMARL_MATES_CACHE`` or ``~/.cache/benchmarl_mates``."""
    return Path(
        os.environ.get("BENCHMARL_MATES_CACHE", "~/.cache/benchmarl_mates")
    ).expanduser()


def algorithm_name(config: AlgorithmConfig) -> str:
    """BenchMARL's registry name of ``config``'s algorithm (MATES variants: their base)."""
    for name, config_class in algorithm_config_registry.items():
        if type(config) is config_class:
            return name
    for name, config_class in algorithm_config_registry.items():
        if isinstance(config, config_class):
            return name
    raise ValueError(f"{type(config).__name__} is not a registered BenchMARL algorithm")


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return value


@dataclasses.dataclass
class SoloPhase:
    """Everything that determines a solo experiment.

    Args:
        task_name: the multi-agent task, "env/task" (its counterpart is derived).
        task_config: the multi-agent task's config.
        algorithm_config: the algorithm of the solo phase (MATES' variants train like
            BenchMARL's when nothing is frozen; they also handle shared encoders).
        actor: model config dict of the solo actor (the backbone of the MATES actor).
        critic: model config dict of the solo critic.
        experiment_config: training settings (frames, lr, batches) for the solo phase.
        seed: the seed.
        cache_dir: where solo runs are kept.
    """

    task_name: str
    task_config: Dict[str, Any]
    algorithm_config: AlgorithmConfig
    actor: Dict[str, Any]
    critic: Dict[str, Any]
    experiment_config: ExperimentConfig
    seed: int
    cache_dir: Path = dataclasses.field(default_factory=default_cache_dir)

    @property
    def counterpart_config(self) -> Dict[str, Any]:
        return single_agent_counterpart(self.task_name, self.task_config)

    def key_fields(self) -> Dict[str, Any]:
        experiment = {
            k: v
            for k, v in dataclasses.asdict(self.experiment_config).items()
            if k not in _NOT_IN_KEY
        }
        return _plain(
            {
                "task": self.task_name,
                "task_config": self.counterpart_config,
                "algorithm": algorithm_name(self.algorithm_config),
                "algorithm_config": dataclasses.asdict(self.algorithm_config),
                "actor": self.actor,
                "critic": self.critic,
                "experiment": experiment,
                "seed": self.seed,
            }
        )

    def key(self) -> str:
        fields = self.key_fields()
        digest = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()
        frames = self.experiment_config.get_max_n_frames(
            self.algorithm_config.on_policy()
        )
        name = self.task_name.replace("/", "-")
        return f"{name}_{fields['algorithm']}_seed{self.seed}_frames{frames}_{digest[:12]}"

    @property
    def folder(self) -> Path:
        return self.cache_dir / "solo" / self.key()

    def cached_checkpoint(self) -> Optional[Path]:
        manifest = self.folder / _MANIFEST
        if not manifest.is_file():
            return None
        checkpoint = self.folder / json.loads(manifest.read_text())["checkpoint"]
        return checkpoint if checkpoint.is_file() else None

    def checkpoint(self) -> Path:
        """The solo checkpoint: reused from the cache, else trained now (and cached)."""
        cached = self.cached_checkpoint()
        if cached is not None:
            print(f"[benchmarl-mates] solo phase reused: {cached}", flush=True)
            return cached
        return self.run()

    def run(self) -> Path:
        """Trains the solo experiment into a scratch folder, then moves it into the cache."""
        scratch = self.folder.with_name(f"{self.folder.name}.tmp{os.getpid()}")
        shutil.rmtree(scratch, ignore_errors=True)
        scratch.mkdir(parents=True)
        print(
            f"[benchmarl-mates] solo phase: {algorithm_name(self.algorithm_config)} on the "
            f"single-agent counterpart of {self.task_name} -> {self.folder}",
            flush=True,
        )
        experiment = Experiment(
            task=task_config_registry[self.task_name].get_task(self.counterpart_config),
            algorithm_config=self.algorithm_config,
            model_config=model_config_from_dict(self.actor),
            critic_model_config=model_config_from_dict(self.critic),
            seed=self.seed,
            config=dataclasses.replace(
                self.experiment_config,
                save_folder=str(scratch),
                checkpoint_at_end=True,
                checkpoint_interval=0,
                keep_checkpoints_num=1,
                restore_file=None,
            ),
        )
        experiment.run()
        checkpoints = sorted(scratch.glob("*/checkpoints/checkpoint_*.pt"))
        if len(checkpoints) != 1:
            raise RuntimeError(f"solo phase left {len(checkpoints)} checkpoints in {scratch}")
        manifest = {
            "checkpoint": str(checkpoints[0].relative_to(scratch)),
            "key": self.key_fields(),
        }
        (scratch / _MANIFEST).write_text(json.dumps(manifest, indent=1))
        shutil.rmtree(self.folder, ignore_errors=True)
        scratch.rename(self.folder)
        checkpoint = self.folder / manifest["checkpoint"]
        print(f"[benchmarl-mates] solo checkpoint: {checkpoint}", flush=True)
        return checkpoint
