"""The solo phase: the algorithm trained alone on the task's single-agent counterpart, the
first line of MATES' Algorithm 1 (pi_solo <- RL-Train(G_solo)), as a prerequisite run.

MATES' algorithms run it when they are built (``algorithms/common.py``), before any model
is: so under ``python -m benchmarl.run`` it starts where its errors surface as themselves.
The ``solo`` node (:class:`RunSettings`) says how: a given checkpoint, or the phase's
own experiment overrides, cache folder and a forced retrain.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from benchmarl.algorithms.common import AlgorithmConfig
from benchmarl.experiment import ExperimentConfig

from benchmarl_mates.checkpoints import agents_held, CheckpointError
from benchmarl_mates.option_checks import check_options
from benchmarl_mates.prerequisites.run import default_cache_dir, find_record, PrerequisiteRun
from benchmarl_mates.prerequisites.selection import check_selection
from benchmarl_mates.tasks.registry import profile_of


@dataclass
class RunSettings:
    """``solo.*``: where the solo checkpoint comes from.

    Args:
        checkpoint: a BenchMARL checkpoint of the solo experiment (``None``: train the solo
            phase, or reuse it from the cache).
        experiment: experiment fields that differ for the solo phase (e.g. frames).
        algorithm: algorithm fields that differ for the solo phase (e.g.
            ``algorithm.entropy_coef=0.01 +solo.algorithm.entropy_coef=0.0``: an entropy
            bonus in the multi-agent phase only, on the same solo policy).
        cache_dir: the cache (``None``: ``$BENCHMARL_MATES_CACHE`` or
            ``~/.cache/benchmarl_mates``).
        retrain: train the solo phase again even if it is cached.
        select: which checkpoint the run keeps: ``last`` (BenchMARL's checkpoint at end) or
            ``best`` (of its evaluations, by mean return; ``prerequisites/selection.py``).
    """

    checkpoint: Optional[str] = None
    experiment: Dict[str, Any] = field(default_factory=dict)
    algorithm: Dict[str, Any] = field(default_factory=dict)
    cache_dir: Optional[str] = None
    retrain: bool = False
    select: str = "last"

    def check(self, node: str) -> None:
        """Types, as ``<node>.<option>`` (``solo``, ``expert``)."""
        check_options(node, vars(self), {"retrain": "bool"})
        check_selection(self.select, node)
        for name in ("experiment", "algorithm"):
            if not isinstance(getattr(self, name), dict):
                raise ValueError(
                    f"{node}.{name}={getattr(self, name)!r}: must be a mapping of {name} fields; e.g. "
                    f"+{node}.{name}.{EXAMPLE_OVERRIDES[name]}."
                )
        if self.checkpoint is not None and not isinstance(self.checkpoint, str):
            raise ValueError(f"{node}.checkpoint={self.checkpoint!r}: must be a path to a BenchMARL checkpoint (or null).")

    def cache_path(self) -> Path:
        """``cache_dir``, or the default cache (``$BENCHMARL_MATES_CACHE``)."""
        return default_cache_dir() if self.cache_dir is None else Path(self.cache_dir).expanduser()


#: what each kind of prerequisite run is, for the errors
RUN_KINDS = {
    "solo": "a policy trained alone on the task's single-agent counterpart",
    "expert": "Classic MARL trained on the multi-agent task",
}

#: an example override of each config a prerequisite run may override, for the error
EXAMPLE_OVERRIDES = {"experiment": "max_n_frames=600000", "algorithm": "entropy_coef=0.0"}


def with_overrides(config, overrides: Dict[str, Any], where: str):
    """``config`` (BenchMARL's experiment or algorithm config) with a prerequisite run's
    overrides ``where`` (e.g. ``solo.experiment``), refusing unknown fields."""
    kind = where.rsplit(".", 1)[-1]
    fields = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ValueError(
            f"{where} has unknown {kind} fields {unknown}: use fields of "
            f"BenchMARL's {kind} config (e.g. +{where}.{EXAMPLE_OVERRIDES[kind]})."
        )
    return dataclasses.replace(config, **overrides)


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
    return PrerequisiteRun(
        kind="solo",
        task_name=task_name,
        task_config=profile_of(task_name).counterpart(dict(task_config)),
        algorithm_config=with_overrides(algorithm_config, settings.algorithm, "solo.algorithm"),
        actor=actor,
        critic=critic,
        experiment_config=with_overrides(experiment_config, settings.experiment, "solo.experiment"),
        seed=seed,
        cache_dir=settings.cache_path(),
        retrain=settings.retrain,
        select=settings.select,
    )


def _differences(theirs: Any, ours: Any) -> str:
    if isinstance(theirs, dict) and isinstance(ours, dict):
        keys = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
        return ", ".join(f"{k}: {theirs.get(k)!r} there, {ours.get(k)!r} here" for k in keys)
    return f"{theirs!r} there, {ours!r} here"


def check_solo_checkpoint(
    checkpoint: str,
    phase: Optional[PrerequisiteRun],
    groups: Sequence[str],
    observation: Dict[str, List[int]],
    action: Dict[str, List[int]],
    narrower_observation: bool = False,
    agents: int = 1,
    kind: str = "solo",
    team_key: Optional[str] = None,
) -> None:
    """Refuses a solo checkpoint that was not trained for this run, before any model is built
    (with ``kind="expert"`` and the team's ``agents``: an expert-guided baseline's expert).

    With a record (``run.json``, written by the solo phase): its task, counterpart config and
    algorithm must be ``phase``'s, its per-agent observation and action shapes this run's.
    Without one (a user's own BenchMARL run): it must hold the experience of ``agents`` agents.
    ``narrower_observation`` (full fine-tuning widens the input layer): the counterpart
    config and the observation may differ, the weights' shapes are checked when loaded.
    ``team_key`` (an expert's): that task config field may differ. A parameter-shared expert
    labels the agents of any team the same way (the team-size evaluation of an R2BC run
    rebuilds it at other sizes).
    """
    trained_on = "this task's single-agent counterpart" if kind == "solo" else "this task"
    fix = (
        f"Leave {kind}.checkpoint unset to train (or reuse) the matching {kind} run, or pass "
        f"a checkpoint of {trained_on} and algorithm."
    )
    record = find_record(checkpoint)
    if record is None:
        for group in groups:
            held = agents_held(checkpoint, group)
            if held not in (None, agents):
                raise CheckpointError(
                    f"{checkpoint} holds the experience of {held} agents in group '{group}' "
                    f"(its replay buffer), but {'a solo policy is trained alone' if kind == 'solo' else f'this team has {agents}'}. {fix}"
                )
        return
    held = record.get("key", {}).get("kind")
    if held is not None and held != kind:
        raise CheckpointError(
            f"The {kind} checkpoint {checkpoint} comes from a prerequisite run of kind '{held}' "
            f"({RUN_KINDS.get(held, held)}), not '{kind}' ({RUN_KINDS.get(kind, kind)}). {fix}"
        )
    if phase is not None:
        theirs = record.get("key", {})
        fields = ("task", "algorithm") if narrower_observation else ("task", "task_config", "algorithm")
        ours_fields = phase.key_fields()
        for field_name in fields:
            mine, ours = theirs.get(field_name), ours_fields[field_name]
            if field_name == "task_config" and team_key is not None and isinstance(mine, dict):
                mine, ours = ({k: v for k, v in c.items() if k != team_key} for c in (mine, ours))
            if mine != ours:
                raise CheckpointError(
                    f"The {kind} checkpoint {checkpoint} was trained with another "
                    f"{field_name} ({_differences(mine, ours)}). {fix}"
                )
    for name, shapes in (("observation", observation), ("action", action)):
        if name in record and record[name] != shapes and not (narrower_observation and name == "observation"):
            raise CheckpointError(
                f"The {kind} checkpoint {checkpoint} was trained on {name}s of per-agent shape "
                f"{record[name]}, this run has {shapes}. {fix}"
            )
