"""A prerequisite run: a BenchMARL experiment another run needs (MATES' solo phase; the
expert of an expert-guided baseline), trained once and reused from a cache.

A run is cached under a key made of every setting that determines its weights (kind, task
and task config, algorithm, actor and critic model configs, seed, training settings incl.
frames). Its folder holds the BenchMARL run and ``run.json``, the record of what it was
trained on: the checkpoint's path, the key fields, the per-agent observation and action
shapes, the frames, the package version and the machine (CPU, torch threads and versions:
not settings, so not in the key, though trained again elsewhere they change the weights).
The folder is a :class:`CacheEntry` (``cache.py``: atomic, waits for another process
training the same run); a corrupt entry is reported with its path and trained again.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
from contextlib import contextmanager
from importlib.metadata import version
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Tuple

from benchmarl.algorithms import algorithm_config_registry
from benchmarl.algorithms.common import AlgorithmConfig
from benchmarl.environments import task_config_registry
from benchmarl.experiment import Experiment, ExperimentConfig

from benchmarl_mates.checkpoints import CheckpointError
from benchmarl_mates.digests import file_sha256, is_sha256
from benchmarl_mates.machine import machine_facts
from benchmarl_mates.models.solo_network import model_config_from_dict
from benchmarl_mates.option_checks import check_algorithm, check_experiment, trained_frames
from benchmarl_mates.prerequisites.cache import (
    CACHE_VARIABLE, CacheEntry, check_cache_dir, default_cache_dir, is_out_of_space, saved_bytes,
)
from benchmarl_mates.prerequisites.selection import BestEvaluationCheckpoint, check_selection, Headline
from benchmarl_mates.tasks.profile import acts_continuous
from benchmarl_mates.tasks.registry import profile_of

#: Experiment fields that change where and how a run is logged, not its weights.
_NOT_IN_KEY = {
    "save_folder", "restore_file", "restore_map_location", "loggers", "render",
    "create_json", "project_name", "wandb_extra_kwargs", "checkpoint_interval",
    "checkpoint_at_end", "keep_checkpoints_num", "exclude_buffer_from_checkpoint",
    "evaluation", "evaluation_interval", "evaluation_episodes",
    "evaluation_deterministic_actions", "evaluation_static",
}
MANIFEST = "run.json"
#: where the run computes, which decides nothing of what it learns but float rounding: one
#: entry serves every device (its checkpoint loads anywhere, map_location="cpu"); the key
#: writes them as "cpu", so that entries made before this rule keep their keys, and the
#: record (run.json's "devices") says where the entry was really trained
DEVICE_FIELDS = ("sampling_device", "train_device", "buffer_device")


def algorithm_name(config: AlgorithmConfig) -> str:
    """BenchMARL's registry name of ``config``'s algorithm (MATES variants: their base)."""
    for name, config_class in algorithm_config_registry.items():
        if type(config) is config_class:
            return name
    for name, config_class in algorithm_config_registry.items():
        if isinstance(config, config_class):
            return name
    raise ValueError(f"{type(config).__name__} is not a registered BenchMARL algorithm")


def algorithm_fields(config: AlgorithmConfig) -> Dict[str, Any]:
    """The fields of ``config`` that BenchMARL's own algorithm config has (a MATES
    variant's extra fields say how to prepare a run, not how it trains)."""
    base = algorithm_config_registry[algorithm_name(config)]
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(base)}


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    return value


def spec_shapes(spec) -> Dict[str, List[int]]:
    """Per-agent shapes of a grouped spec's leaves, e.g. ``{"agents/observation": [18]}``."""
    return {"/".join(key): list(leaf.shape[1:]) for key, leaf in spec.items(True, True)}


class RecordError(ValueError):
    """A ``run.json`` that cannot be read as a prerequisite run's record; says which and why."""

    def __init__(self, path: Path, why: str):
        super().__init__(f"{path} cannot be read ({why})")


#: the fields of ``run.json`` its readers rely on, and the type each must have
_RECORD_TYPES = {"checkpoint": str, "checkpoint_sha256": str, "earlier_checkpoints": list, "key": dict,
                 "observation": dict, "action": dict, "frames": int}


def read_record(folder: Path) -> Dict[str, Any]:
    """``folder``'s ``run.json``: the fields its readers rely on of their types, every
    checkpoint it names (its own, ``earlier_checkpoints``') a path inside ``folder`` with a
    sha256; :class:`RecordError` for any other (an unreadable file, a hand-edited one)."""
    path = folder / MANIFEST
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise RecordError(path, type(error).__name__) from None
    if not isinstance(record, dict):
        raise RecordError(path, f"a {type(record).__name__}, not a record")
    for name, kind in _RECORD_TYPES.items():
        if name in record and (not isinstance(record[name], kind) or isinstance(record[name], bool)):
            raise RecordError(path, f"its {name} is {record[name]!r}, not a {kind.__name__}")
    if "checkpoint" not in record:
        raise RecordError(path, "it names no checkpoint")
    earlier = record.get("earlier_checkpoints", [])
    for entry in [record, *earlier]:
        if entry is not record and not (isinstance(entry, dict) and isinstance(entry.get("checkpoint"), str)):
            raise RecordError(path, f"its earlier_checkpoints holds {entry!r}, not a checkpoint with its sha256")
        if "checkpoint_sha256" in entry or entry is not record:
            if not is_sha256(entry.get("checkpoint_sha256")):
                raise RecordError(path, f"its checkpoint_sha256 of {entry['checkpoint']} is "
                                        f"{entry.get('checkpoint_sha256')!r}, not a sha256 (64 hex digits)")
        inside = os.path.normpath(entry["checkpoint"])
        if os.path.isabs(inside) or inside == os.pardir or inside.startswith(os.pardir + os.sep):
            raise RecordError(path, f"its checkpoint {entry['checkpoint']!r} lies outside {folder}")
    return record


def find_record(checkpoint: str | Path) -> Optional[Tuple[Path, Dict[str, Any]]]:
    """The folder and ``run.json`` (:func:`read_record`) of the prerequisite run whose folder
    holds ``checkpoint`` as named, links not followed (a link inside an entry is that entry's
    file, compared with its record); ``None`` for a checkpoint of any other BenchMARL run."""
    for folder in list(Path(os.path.abspath(Path(checkpoint).expanduser())).parents)[:4]:
        if (folder / MANIFEST).is_file():
            return folder, read_record(folder)
    return None


def check_run_configs(kind: str, select: str, algorithm_config, experiment_config) -> None:
    """The ``kind`` run's own settings, as it will train with them (the settings' overrides
    applied): its checkpoint selection, experiment and algorithm numbers, frames. The same
    checks before a prerequisite is built and in the run's option checks (the plan's)."""
    check_selection(select, kind)
    if select != "last" and not experiment_config.evaluation:
        raise ValueError(
            f"{kind}.select={select} picks the checkpoint of the {kind} run's best "
            "evaluation, but experiment.evaluation is off: set experiment.evaluation=true "
            f"(or +{kind}.experiment.evaluation=true), or {kind}.select=last."
        )
    check_experiment(experiment_config, f"{kind}.experiment")
    check_algorithm(algorithm_config, f"{kind}.algorithm")
    trained_frames(experiment_config, algorithm_config.on_policy(), f"{kind}.experiment", f"The {kind} run")


def checkpoint_bytes(experiment: Experiment) -> int:
    """About what a checkpoint of ``experiment`` will take, from when it is set up: its losses'
    state plus, off-policy with the buffer saved, its replay buffer when full (frames x bytes
    a frame); the rest of BenchMARL's checkpoint (counters, the collector's state) is small."""
    needed = saved_bytes({k: loss.state_dict() for k, loss in experiment.losses.items()})
    if not experiment.on_policy and not experiment.config.exclude_buffer_from_checkpoint:
        fake = experiment.test_env.fake_tensordict()
        frame = sum(v.numel() * v.element_size() for v in fake.values(True, True)) / max(1, fake.numel())
        frames = min(experiment.config.get_max_n_frames(False), experiment.config.off_policy_memory_size)
        needed += int(2 * frames * frame)  # the buffer holds processed keys beside the env's
    return int(needed * 1.1) + (1 << 20)


#: the prerequisite runs whose own experiment is being built now (innermost last)
_BUILDING: List[str] = []


@contextmanager
def building_prerequisite(kind: str) -> Iterator[None]:
    """Within it, an experiment built is a prerequisite's own (the solo phase's, the
    demonstrations' expert), not the job's run: its step copies none of the job's records."""
    _BUILDING.append(kind)
    try:
        yield
    finally:
        _BUILDING.pop()


def building_a_prerequisite() -> bool:
    return bool(_BUILDING)


class TrainingForbidden(RuntimeError):
    """A prerequisite run would train where nothing may (the evaluator, the inspection)."""


#: why no prerequisite may train now (innermost last), set by :func:`training_forbidden`
_FORBIDDEN: List[str] = []


@contextmanager
def training_forbidden(reason: str) -> Iterator[None]:
    """Within it a prerequisite run that is not cached is refused with ``reason`` (where
    ``<kind>`` reads as the run's kind: solo, expert) instead of trained, and nothing is made
    in the cache: what only reads a run (the evaluator, the inspection) never trains."""
    _FORBIDDEN.append(reason)
    try:
        yield
    finally:
        _FORBIDDEN.pop()


@dataclasses.dataclass
class PrerequisiteRun:
    """Everything that determines a prerequisite experiment.

    Args:
        kind: what the run is for ("solo", "expert"); part of the key and the folder name.
        task_name: the task to train on, "env/task".
        task_config: its config.
        algorithm_config: the algorithm (a MATES variant trains as BenchMARL's when nothing
            is frozen, and handles shared encoders).
        actor: model config dict of the actor.
        critic: model config dict of the critic.
        experiment_config: training settings (frames, lr, batches).
        seed: the seed.
        cache_dir: where runs are kept.
        cache_setting: the setting that chose ``cache_dir``, as the errors name it.
        retrain: train again even if the cache holds the run.
        select: which checkpoint the run keeps, ``last``, ``best`` (of its evaluations, by
            return) or ``best_headline`` (by the task's headline metric;
            ``prerequisites/selection.py``).
    """

    kind: str
    task_name: str
    task_config: Dict[str, Any]
    algorithm_config: AlgorithmConfig
    actor: Dict[str, Any]
    critic: Dict[str, Any]
    experiment_config: ExperimentConfig
    seed: int
    cache_dir: Path = dataclasses.field(default_factory=default_cache_dir)
    cache_setting: str = CACHE_VARIABLE
    retrain: bool = False
    select: str = "last"

    def __post_init__(self):
        check_run_configs(self.kind, self.select, self.algorithm_config, self.experiment_config)
        if self.select == "best_headline":
            self.headline()  # a task without a profile has no headline: stops here

    def headline(self) -> Headline:
        """The task's headline metric, as ``select=best_headline`` judges evaluations by it."""
        profile = profile_of(self.task_name)
        return Headline(profile.headline, profile.episode_metrics, profile.headline in profile.lower_is_better)

    def continuous_actions(self) -> bool:
        """The action type the run acts in (``tasks.profile.acts_continuous``)."""
        return acts_continuous(task_config_registry[self.task_name].get_task(self.task_config), self.algorithm_config,
                               self.experiment_config.prefer_continuous_actions)

    def key_fields(self) -> Dict[str, Any]:
        """What decides the run's weights. Written as what the run does: the action type it acts
        in (``prefer_continuous_actions`` under an algorithm or task of one type decides
        nothing); for a solo run, parameter sharing as true (one agent: one network either way,
        of the same shapes), so that equal runs share one entry."""
        experiment = {
            k: "cpu" if k in DEVICE_FIELDS else v
            for k, v in dataclasses.asdict(self.experiment_config).items()
            if k not in _NOT_IN_KEY
        }
        experiment["prefer_continuous_actions"] = self.continuous_actions()
        algorithm_config = algorithm_fields(self.algorithm_config)
        if self.kind == "solo":
            experiment["share_policy_params"] = True
            if "share_param_critic" in algorithm_config:
                algorithm_config["share_param_critic"] = True
        fields = {
            "kind": self.kind,
            "task": self.task_name,
            "task_config": self.task_config,
            "algorithm": algorithm_name(self.algorithm_config),
            "algorithm_config": algorithm_config,
            "actor": self.actor,
            "critic": self.critic,
            "experiment": experiment,
            "seed": self.seed,
        }
        if self.select != "last":  # last adds nothing: such a key is the plain run's
            config = self.experiment_config
            fields["select"] = {
                "select": self.select,
                **{k: getattr(config, k) for k in ("evaluation_interval", "evaluation_episodes",
                                                    "evaluation_deterministic_actions")},
            }
        return _plain(fields)

    def key(self) -> str:
        fields = self.key_fields()
        digest = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()
        on_policy = self.algorithm_config.on_policy()  # the frames trained: whole batches
        frames = self.experiment_config.get_max_n_iters(on_policy) * self.experiment_config.collected_frames_per_batch(on_policy)
        name = self.task_name.replace("/", "-")
        return f"{name}_{fields['algorithm']}_seed{self.seed}_frames{frames}_{digest[:12]}"

    @property
    def folder(self) -> Path:
        return self.cache_dir / self.kind / self.key()

    @property
    def entry(self) -> CacheEntry:
        return CacheEntry(self.folder, self.kind, self.cache_dir)

    @property
    def mismatch_fix(self) -> str:
        """What a refusal of this entry asks for (it is user data: refused, never trained over)."""
        return (f"The {self.kind} cache entry {self.folder} does not match this run or its own record: train it "
                f"again with {self.kind}.retrain=true, or delete that folder.")

    def cached_checkpoint(self) -> Optional[Path]:
        """The checkpoint the entry's record names, or ``None`` (not cached). An unreadable
        or missing record is refused here, and one whose key is not this run's (the entry's
        folder is named for the key: a record that holds another is another run's, copied or
        linked in); the checkpoint is compared with the record by the caller
        (``settings.check_prerequisite_checkpoint``, its digest first): gone, damaged or
        replaced, it is refused the same way."""
        manifest = self.folder / MANIFEST
        if not manifest.is_file():
            if self.folder.exists():  # an entry is made whole by one rename: its record was removed since
                raise CheckpointError(f"The {self.kind} cache entry {self.folder} has no record ({MANIFEST}), so its "
                                      f"files cannot be known by their content. {self.mismatch_fix}")
            return None
        try:
            record = read_record(self.folder)
        except RecordError as error:
            raise CheckpointError(f"The {self.kind} cache entry's record {error}. {self.mismatch_fix}") from None
        ours = json.loads(json.dumps(self.key_fields()))  # as the record holds it
        if record.get("key") != ours:
            theirs = record.get("key") or {}
            differing = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
            raise CheckpointError(f"The {self.kind} cache entry's record {manifest} is another run's: its key differs "
                                  f"in {', '.join(differing)}. {self.mismatch_fix}")
        return self.folder / record["checkpoint"]

    def checkpoint(self) -> Path:
        """The run's checkpoint: reused from the cache (after waiting for another process
        that is training it), else trained now (and cached). Where training is forbidden (a
        reader), the cache is only looked in: nothing is made or cleared there."""
        if _FORBIDDEN:
            self.entry.wait_for_others()
            cached = None if self.retrain else self.cached_checkpoint()
            if cached is None:
                self.refuse_if_forbidden()
            print(f"[benchmarl-mates] {self.kind} phase reused: {cached}", flush=True)
            return cached
        check_cache_dir(self.cache_dir, self.cache_setting, self.kind)  # a file, or a folder that cannot be made
        self.entry.clear_stale()
        if not self.retrain:
            self.entry.wait_for_others()
            cached = self.cached_checkpoint()
            if cached is not None:
                print(f"[benchmarl-mates] {self.kind} phase reused: {cached}", flush=True)
                return cached
        return self.run()

    def _trained_experiment(self, scratch: Path, selection: Optional[BestEvaluationCheckpoint]) -> Experiment:
        """The run's BenchMARL experiment, saved under ``scratch``, after training (once the
        disk has room for its checkpoint)."""
        with building_prerequisite(self.kind):  # its step records nothing of the job that needs it
            experiment = Experiment(
                task=task_config_registry[self.task_name].get_task(self.task_config),
                algorithm_config=self.algorithm_config,
                model_config=model_config_from_dict(self.actor),
                critic_model_config=model_config_from_dict(self.critic),
                seed=self.seed,
                config=dataclasses.replace(
                    self.experiment_config,
                    save_folder=str(scratch),
                    checkpoint_at_end=selection is None,
                    checkpoint_interval=0,
                    keep_checkpoints_num=1,
                    restore_file=None,
                ),
                callbacks=[selection] if selection is not None else None,
            )
        self.entry.check_room(checkpoint_bytes(experiment), scratch)
        experiment.run()
        return experiment

    def _recorded_checkpoints(self) -> List[Dict[str, str]]:
        """``[{"checkpoint", "checkpoint_sha256"}]`` the entry holds now (its own, and those it
        kept), as its record names them; none for an entry without a readable record."""
        try:
            record = read_record(self.folder)
        except RecordError:
            return []
        own = [{k: record[k] for k in ("checkpoint", "checkpoint_sha256")}] if "checkpoint_sha256" in record else []
        return own + list(record.get("earlier_checkpoints", []))

    def refuse_if_forbidden(self) -> None:
        """``TrainingForbidden`` with the reader's reason, where training is forbidden."""
        if _FORBIDDEN:
            raise TrainingForbidden(f"The {self.kind} run {self.folder} is not in the cache, and "
                                    f"{_FORBIDDEN[-1].replace('<kind>', self.kind)}.")

    def run(self) -> Path:
        """Trains the experiment into a scratch folder, then moves it into the cache."""
        self.refuse_if_forbidden()
        entry = self.entry
        scratch = entry.scratch()
        print(
            f"[benchmarl-mates] {self.kind} phase: {algorithm_name(self.algorithm_config)} on "
            f"{'the single-agent counterpart of ' if self.kind == 'solo' else ''}"
            f"{self.task_name} -> {self.folder}",
            flush=True,
        )
        selection = None
        if self.select != "last":
            selection = BestEvaluationCheckpoint(self.headline() if self.select == "best_headline" else None)
        try:
            try:  # the disk may fill while the experiment sets up (its logger) or runs
                experiment = self._trained_experiment(scratch, selection)
            except (OSError, RuntimeError) as error:
                if is_out_of_space(error):
                    raise entry.out_of_space(error) from error
                raise
            checkpoints = sorted(scratch.glob("*/checkpoints/checkpoint_*.pt"))
            if selection is not None and selection.selected is None:
                raise RuntimeError(
                    f"{self.kind}.select={self.select} kept no checkpoint: the {self.kind} run in "
                    f"{scratch} made no evaluation; set experiment.evaluation_interval to at "
                    f"most its frames, or {self.kind}.select=last."
                )
            if len(checkpoints) != 1:
                raise RuntimeError(
                    f"the {self.kind} phase left {len(checkpoints)} checkpoints in {scratch}"
                )
            manifest = {
                "checkpoint": str(checkpoints[0].relative_to(scratch)),
                "checkpoint_sha256": file_sha256(checkpoints[0]),  # what every reuse compares
                # those of the entry this one replaces, whose folders it keeps (CacheEntry.commit)
                "earlier_checkpoints": self._recorded_checkpoints(),
                "key": self.key_fields(),
                "observation": spec_shapes(experiment.observation_spec),
                "action": spec_shapes(experiment.action_spec),
                "frames": experiment.total_frames,
                "devices": {d: str(getattr(self.experiment_config, d)) for d in DEVICE_FIELDS},
                "machine": machine_facts(),
                **({"selected": selection.selected} if selection is not None else {}),
                "package_version": version("benchmarl-mates"),
            }
            (scratch / MANIFEST).write_text(json.dumps(manifest, indent=1))
        except BaseException:
            shutil.rmtree(scratch, ignore_errors=True)
            raise
        entry.commit(scratch)
        checkpoint = self.folder / manifest["checkpoint"]
        chosen = manifest.get("selected")
        print(
            f"[benchmarl-mates] {self.kind} checkpoint: {checkpoint}"
            + (f" (best evaluation: {_judged(chosen)} at {chosen['frames']} of {manifest['frames']} frames)"
               if chosen else ""),
            flush=True,
        )
        return checkpoint


def _judged(selected: Dict[str, Any]) -> str:
    """What picked a ``best`` checkpoint: its headline metric (if it chose) and its return."""
    shown = f"return {selected['evaluation_return']:.3f}"
    if "headline" in selected:
        shown = f"{selected['headline']} {selected['headline_value']:.3f}, {shown}"
    return shown
