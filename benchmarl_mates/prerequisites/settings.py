"""Prerequisite checkpoints, resolved once: the settings node of a kind of prerequisite
(``solo.*``, ``expert.*``), the run those settings configure, and the one path by which a
checkpoint reaches a run: given (``<kind>.checkpoint``) or trained / reused from the cache,
then checked against the run, whatever door it came in by.
"""
from __future__ import annotations

import dataclasses
import os
import random
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import torch

from benchmarl_mates.checkpoints import (
    agents_held,
    checkpoint_description,
    CheckpointError,
    load_checkpoint,
    network_state,
)
from benchmarl_mates.digests import check_content, missing_digest
from benchmarl_mates.losses import family_name
from benchmarl_mates.option_checks import check_options
from benchmarl_mates.prerequisites.cache import cache_setting, default_cache_dir
from benchmarl_mates.prerequisites.run import find_record, MANIFEST, PrerequisiteRun, RecordError
from benchmarl_mates.prerequisites.selection import check_selection


@contextmanager
def preserved_random_state():
    """Restores Python's, NumPy's and torch's random state on exit."""
    states = random.getstate(), np.random.get_state(), torch.random.get_rng_state()
    # a CPU-configured run on a GPU machine starts no CUDA context for this
    cuda = torch.cuda.get_rng_state_all() if torch.cuda.is_available() and torch.cuda.is_initialized() else None
    try:
        yield
    finally:
        random.setstate(states[0])
        np.random.set_state(states[1])
        torch.random.set_rng_state(states[2])
        if cuda is not None:
            torch.cuda.set_rng_state_all(cuda)


@dataclass
class RunSettings:
    """``solo.*`` (``expert.*`` likewise): where a prerequisite checkpoint comes from.

    Args:
        checkpoint: a BenchMARL checkpoint of the prerequisite experiment (``None``: train
            the run, or reuse it from the cache).
        experiment: experiment fields that differ for the prerequisite run (e.g. frames).
        algorithm: algorithm fields that differ for it (e.g.
            ``algorithm.entropy_coef=0.01 +solo.algorithm.entropy_coef=0.0``: an entropy
            bonus in the multi-agent phase only, on the same solo policy).
        cache_dir: the cache (``None``: ``$BENCHMARL_MATES_CACHE`` or
            ``~/.cache/benchmarl_mates``).
        retrain: train the run again even if it is cached.
        select: which checkpoint the run keeps: ``last`` (BenchMARL's checkpoint at end),
            ``best`` (of its evaluations, by mean return) or ``best_headline`` (by the task's
            headline metric; ``prerequisites/selection.py``).
        policy: ``solo`` only: a solo policy trained outside BenchMARL, a TorchScript file or
            ``package.module:function`` (``models/external_network.py``); no solo phase runs.
        critic: ``solo`` only, with ``policy``: its critic likewise (``None``: the critic is
            BenchMARL's MLP, trained from scratch).
    """

    checkpoint: Optional[str] = None
    experiment: Dict[str, Any] = field(default_factory=dict)
    algorithm: Dict[str, Any] = field(default_factory=dict)
    cache_dir: Optional[str] = None
    retrain: bool = False
    select: str = "last"
    policy: Optional[str] = None
    critic: Optional[str] = None

    def check(self, node: str) -> None:
        """Types, as ``<node>.<option>`` (``solo``, ``expert``)."""
        check_options(node, vars(self), {"retrain": "bool"})
        check_options(node, vars(self), {"policy": "text", "critic": "text"}, optional=("policy", "critic"),
                      examples={"policy": "my_package.policies:solo_actor", "critic": "critic.pt"})
        if node != "solo" and (self.policy or self.critic):
            raise ValueError(f"{node}.policy / {node}.critic: only the solo phase takes a network trained elsewhere "
                             "(solo.policy, solo.critic).")
        if self.critic and not self.policy:
            raise ValueError(f"{node}.critic={self.critic} without {node}.policy: give the policy it belongs to "
                             f"({node}.policy=...), or drop {node}.critic.")
        if self.policy and self.checkpoint:
            raise ValueError(f"{node}.policy and {node}.checkpoint are both set: the frozen policy comes from one of "
                             "them; drop the other.")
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

#: what a checkpoint of each kind was trained on, for the errors
TRAINED_ON = {"solo": "this task's single-agent counterpart", "expert": "this task"}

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


def configured_run(kind: str, settings: RunSettings, **fields) -> PrerequisiteRun:
    """The ``kind`` run of :class:`PrerequisiteRun` ``fields`` (task, algorithm, networks,
    experiment, seed), with the settings' algorithm and experiment overrides and cache."""
    return PrerequisiteRun(
        kind=kind,
        **{
            **fields,
            "algorithm_config": with_overrides(fields["algorithm_config"], settings.algorithm, f"{kind}.algorithm"),
            "experiment_config": with_overrides(fields["experiment_config"], settings.experiment, f"{kind}.experiment"),
        },
        cache_dir=settings.cache_path(),
        cache_setting=cache_setting(kind, settings.cache_dir),
        retrain=settings.retrain,
        select=settings.select,
    )


def resolve_checkpoint(
    kind: str, settings: RunSettings, run: Optional[PrerequisiteRun], given_as: Optional[str] = None, **checks
) -> str:
    """The checkpoint of the ``kind`` prerequisite: ``settings.checkpoint`` if given, else
    ``run``'s (trained now or reused, the caller's random state untouched), checked against
    ``run`` by :func:`check_prerequisite_checkpoint` (``checks``: its other arguments).
    ``run`` may be ``None`` only with a given checkpoint (a task without a profile).
    ``given_as``: the setting that gave the checkpoint (default ``<kind>.checkpoint``), which
    the errors name; a checkpoint from the cache has its errors speak of the cache."""
    setting = given_as or f"{kind}.checkpoint"
    checkpoint = settings.checkpoint or None  # <kind>.checkpoint= (empty) means: train
    if checkpoint is not None:
        load_checkpoint(checkpoint, fix=(
            f"point {setting} at a readable BenchMARL checkpoints/checkpoint_<frames>.pt of one {kind} run "
            f"({RUN_KINDS[kind]}), or leave it unset to train (or reuse) the {kind} run"))
        fix = (f"Point {setting} at a checkpoint of {TRAINED_ON[kind]} and algorithm, or leave it unset "
               f"to train (or reuse) the matching {kind} run.")
    else:
        with preserved_random_state():
            checkpoint = str(run.checkpoint())
        fix = run.mismatch_fix
    check_prerequisite_checkpoint(checkpoint, run, kind=kind, fix=fix, **checks)
    return checkpoint


def _differences(theirs: Any, ours: Any) -> str:
    if isinstance(theirs, dict) and isinstance(ours, dict):
        keys = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
        return ", ".join(f"{k}: {theirs.get(k)!r} there, {ours.get(k)!r} here" for k in keys)
    return f"{theirs!r} there, {ours!r} here"


def check_prerequisite_checkpoint(
    checkpoint: str,
    phase: Optional[PrerequisiteRun],
    groups: Sequence[str],
    observation: Dict[str, List[int]],
    action: Dict[str, List[int]],
    narrower_observation: bool = False,
    agents: int = 1,
    kind: str = "solo",
    team_key: Optional[str] = None,
    q_networks: Optional[int] = None,
    family: Optional[str] = None,
    fix: Optional[str] = None,
) -> None:
    """Refuses a prerequisite checkpoint that was not trained for this run, before any model
    is built (``kind="solo"``; ``kind="expert"`` with the team's ``agents``: an
    expert-guided baseline's expert).

    With a record (``run.json``, written by the prerequisite run): its task, task config and
    algorithm must be ``phase``'s, its per-agent observation and action shapes this run's.
    Without one (a user's own BenchMARL run): it must hold the experience of ``agents`` agents.
    ``narrower_observation`` (full fine-tuning widens the input layer): the counterpart
    config and the observation may differ, the weights' shapes are checked when loaded.
    ``team_key`` (an expert's): that task config field may differ. A parameter-shared expert
    labels the agents of any team the same way (the team-size evaluation of an R2BC run
    rebuilds it at other sizes). ``q_networks`` (ISAC's): the critic must be that many
    stacked Q-networks, one per slot of SAC's loss. ``family`` (a key of
    ``losses.FAMILIES``): the loss family the checkpoint's own contents must show,
    whatever its record says (a discrete PPO actor has the shapes of a Q-network).
    ``fix``: what each refusal asks for (default: speaks of ``<kind>.checkpoint``).
    """
    fix = fix or (f"Leave {kind}.checkpoint unset to train (or reuse) the matching {kind} run, or pass "
                  f"a checkpoint of {TRAINED_ON[kind]} and algorithm.")
    try:
        found = find_record(checkpoint)
    except RecordError as error:
        raise CheckpointError(f"The {kind} checkpoint {checkpoint}'s record {error}. {fix}") from None
    if found is None:
        for group in groups:
            held = agents_held(checkpoint, group)
            if held not in (None, agents):
                raise CheckpointError(
                    f"{checkpoint} holds the experience of {held} agents in group '{group}' "
                    f"(its replay buffer), but {'a solo policy is trained alone' if kind == 'solo' else f'this team has {agents}'}. {fix}"
                )
        _check_family(checkpoint, groups, family, kind, fix)
        _check_q_networks(checkpoint, groups, q_networks, kind, fix)
        print(f"[benchmarl-mates] {kind} checkpoint {checkpoint} has no record of this package's (run.json): checked "
              f"for its agents and algorithm family and, when loaded, its tensors' shapes; the task and task settings "
              f"it was trained on cannot be checked", flush=True)
        return
    folder, record = found
    _check_recorded_checkpoint(checkpoint, folder, record, kind, fix)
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
    _check_family(checkpoint, groups, family, kind, fix)
    _check_q_networks(checkpoint, groups, q_networks, kind, fix)


def _check_recorded_checkpoint(checkpoint: str, folder: Path, record: Dict[str, Any], kind: str, fix: str) -> None:
    """Refuses a checkpoint that is not, byte for byte, the one its record (``run.json`` in
    ``folder``) describes: the record holds what the checks here read, so a file replaced
    under its name (another seed's, a renamed one) would pass them as the recorded run."""
    if "checkpoint_sha256" not in record:
        raise CheckpointError(missing_digest(folder / MANIFEST, f"its {kind} checkpoint {checkpoint}", fix))
    # the entry's own checkpoint, and those of the runs it replaced (kept for the runs built on them)
    # (paths as named, links not followed: find_record)
    recorded = {Path(os.path.abspath(folder / r["checkpoint"])): r["checkpoint_sha256"]
                for r in [record, *record.get("earlier_checkpoints", [])]}
    path = Path(os.path.abspath(Path(checkpoint).expanduser()))
    if path not in recorded:
        raise CheckpointError(f"The {kind} checkpoint {checkpoint} is not one its record {folder / MANIFEST} "
                              f"describes ({', '.join(map(str, recorded))}). {fix}")
    check_content(path, recorded[path], f"The {kind} checkpoint", f"its record {folder / MANIFEST}", fix, CheckpointError)


def _check_family(checkpoint: str, groups: Sequence[str], family: Optional[str], kind: str, fix: str) -> None:
    """Refuses a checkpoint whose loss is not of ``family`` (``None``: no check), by what it
    holds, ending with ``fix``."""
    for group in groups if family is not None else []:
        found = checkpoint_description(checkpoint, group).family
        if found != family:
            raise CheckpointError(
                f"The {kind} checkpoint {checkpoint} was written by a {family_name(found)} loss, and this "
                f"run's algorithm reads a {family_name(family)} one: its policy's outputs would be read as "
                f"something else. {fix}"
            )


def _check_q_networks(checkpoint: str, groups: Sequence[str], n: Optional[int], kind: str, fix: str) -> None:
    """Refuses Q-networks that are not ``n`` stacked ones (``n=None``: no check), ending
    with ``fix``. A state-value critic is left to the solo network's own check, which names it."""
    for group in groups if n is not None else []:
        held = checkpoint_description(checkpoint, group).critic_network
        if held is None or held.slots is None:  # no stacked Q-networks: the solo network's own check names it
            continue
        critic = network_state(checkpoint, group, "critic")
        if {tuple(v.shape[:1]) for v in critic.values()} == {(n,)} and all(v.dim() >= 2 for v in critic.values()):
            continue
        raise CheckpointError(
            f"The {kind} critic in {checkpoint} is not SAC's {n} stacked Q-networks "
            f"(its tensors have shapes {sorted({tuple(v.shape) for v in critic.values()})}): "
            f"it was trained with another algorithm than ISAC. {fix}"
        )
