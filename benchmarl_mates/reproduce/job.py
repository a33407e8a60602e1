"""One run of a figure: ``python -m benchmarl_mates.reproduce.job [-m] <benchmarl.run overrides>``.

The Hydra app of ``reproduce/fig*.sh`` (primary config ``conf/reproduce.yaml``): composes
exactly as ``benchmarl.run`` at the chosen ``scale=ci|mini|paper``, then

1. trains the run in its folder ``<reproduce.out>/runs/<scale>/<overrides>/`` with the task's
   metric callbacks (a method with nothing to train, Solo or Random policy, is evaluated
   once instead), unless the folder's ``status.json`` says it finished. It checkpoints
   every ``reproduce.checkpoint_frames`` frames (rounded up to whole batches; only the
   newest checkpoint is kept), and a rerun of a killed job resumes from that checkpoint
   (``reproduce/resume.py``);
2. for ``reproduce.figure=fig3|fig4``: evaluates the final policy at each team size
   (``team_sizes.json``, ``benchmarl_mates.evaluate``), unless done.

``status.json`` holds the state (running, done, failed with the error), host, pid, the
wall and CPU time (this process, all its threads) of each step summed over every attempt
(a killed attempt's as of its last checkpoint), the machine of each attempt
(``<step>_machines``: CPU, torch threads and versions, ``benchmarl_mates.machine``) and the
settings each step was done with;
``python -m benchmarl_mates.reproduce.progress`` reads it. A record that cannot be read is
refused with its path, never taken for none. A failed run is recorded and printed, not
raised, so the other runs of a sweep go on (the launchers stop a sweep at its first
exception; the sweep scripts check the records after it); a single run that failed exits
non-zero. A run folder is held by one job at a time (``.lock``, an flock that a killed job
does not leave behind): a second job on it says who holds it and stops. A team-size
evaluation done with other settings (``reproduce.team_sizes``, ``reproduce.episodes``) is
done again with the new ones, saying so. Torch runs on ``reproduce.threads`` threads.
"""
from __future__ import annotations

import fcntl
import json
import os
import socket
import time
import traceback
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Dict, Iterator, Optional, Tuple

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from benchmarl.experiment.callback import Callback

from benchmarl.hydra_config import (
    load_algorithm_config_from_hydra,
    load_experiment_config_from_hydra,
    load_model_config_from_hydra,
    load_task_config_from_hydra,
)

from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.checkpoints import CheckpointError, load_checkpoint
from benchmarl_mates.evaluate import evaluate_team_sizes, latest_checkpoint, run_overrides, write_results
from benchmarl_mates.machine import machine_facts
from benchmarl_mates.option_checks import check_option
from benchmarl_mates.reproduce.resume import (
    checkpoint_frames,
    checkpoint_interval,
    resume_point,
    ResumableExperiment,
    ResumedState,
)
from benchmarl_mates.tasks.registry import profile_of

STATUS_FILE = "status.json"
#: ``reproduce.figure``: the label each script of ``reproduce/`` passes (it also names the
#: script's output folder) -> the steps a job runs for it; a label no script passes is refused
FIGURE_STEPS = {"fig2": ("train",), "fig3": ("train", "team_sizes"), "fig4": ("train", "team_sizes"),
                "gpu_cell": ("train",)}  # gpu_cell.sh: a timing of training, no figure
TEAM_SIZES_FIGURES = tuple(figure for figure, steps in FIGURE_STEPS.items() if "team_sizes" in steps)
#: ``reproduce.*`` (conf/reproduce.yaml): each option's rule (``option_checks``); ``team_sizes`` null or counts
REPRODUCE_RULES = {"figure": tuple(FIGURE_STEPS), "out": "text", "scale": "text", "threads": "count",
                   "checkpoint_frames": "frames", "episodes": "count"}


def check_reproduce(node: Any) -> None:
    """Refuses a ``reproduce.*`` option this job does not have, or a value it cannot mean, before
    any step runs (a finished step is never marked undone for a value that is refused)."""
    unknown = sorted(set(node) - {*REPRODUCE_RULES, "team_sizes"})
    if unknown:
        raise ValueError(f"reproduce has no option {', '.join(unknown)}: its options are "
                         f"{', '.join([*REPRODUCE_RULES, 'team_sizes'])} (conf/reproduce.yaml); fix its spelling or drop it.")
    for name, rule in REPRODUCE_RULES.items():
        check_option(f"reproduce.{name}", node[name], rule)
    sizes = node["team_sizes"]
    if sizes is not None:
        sizes = list(sizes)
        if not sizes or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in sizes) \
                or len(set(sizes)) != len(sizes):
            raise ValueError(f"reproduce.team_sizes={sizes}: must be distinct whole numbers >= 1 (or null: the task's); "
                             "e.g. reproduce.team_sizes=[2,4,8].")


LOCK_FILE = ".lock"


class StatusError(ValueError):
    """A run's ``status.json`` that exists but cannot be read; the message names the fix."""


_NUMBER, _NONE = (int, float), type(None)
#: what each field of ``status.json`` holds (``{step}``: each of :data:`STEPS`); a record is
#: read against it, and a step recorded done must hold what the next steps read of it
STATUS_SCHEMA: Dict[str, Tuple[type, ...]] = {
    "state": (str,), "started": _NUMBER, "failed_step": (str, _NONE), "error": (str, _NONE),
    "traceback": (str, _NONE), "host": (str,), "pid": (int,), "experiment": (str,), "trained": (bool,),
    "frames": (int,), "iterations_s": _NUMBER, "resumed_from": (list,), "damaged_checkpoints": (list,),
    "team_sizes_settings": (dict,), "team_sizes_seed": (int, _NONE),
    "{step}_done": (bool,), "{step}_earlier": (dict, _NONE), "{step}_attempt": (dict, _NONE),
    "{step}_machines": (list,), "{step}_wall_s": _NUMBER, "{step}_cpu_s": _NUMBER, "{step}_attempts": (int,),
}
STEPS = ("train", "team_sizes")
#: the fields a step recorded done must hold
DONE_HOLDS = {"train": ("experiment", "trained")}


def _check_status(status: Any) -> None:
    """Raises ``ValueError`` naming the first field of ``status`` that the schema refuses."""
    if not isinstance(status, dict):
        raise ValueError(f"a {type(status).__name__}, not a record")
    fields = {k.format(step=step): types for k, types in STATUS_SCHEMA.items() for step in STEPS}
    for key, value in status.items():
        if key not in fields:
            raise ValueError(f"'{key}' is no field of a run's record (its fields: {sorted(fields)})")
        if not isinstance(value, fields[key]) or (isinstance(value, bool) and bool not in fields[key]):
            raise ValueError(f"'{key}' is {value!r}, not {' or '.join(t.__name__ for t in fields[key])}")
    for step, holds in DONE_HOLDS.items():
        missing = [k for k in holds if status.get(f"{step}_done") and k not in status]
        if missing:
            raise ValueError(f"it records {step} done but holds no {', '.join(missing)}")


def read_status(folder: Path) -> Dict[str, Any]:
    """The run's ``status.json`` (``{}`` if there is none), read against
    :data:`STATUS_SCHEMA`; one that cannot be read raises :class:`StatusError` with its path
    and the fix."""
    path = folder / STATUS_FILE
    if not path.is_file():
        return {}
    try:
        status = json.loads(path.read_text())
        _check_status(status)
        return status
    except (OSError, ValueError) as error:
        raise StatusError(
            f"{path} cannot be read ({type(error).__name__}: {error}): it is the run's record of what it did and "
            f"cost, so it is not taken for none. Restore it, or delete it (and the run's experiment folder) to "
            f"run the job again from nothing."
        ) from None


def write_status(folder: Path, **changes: Any) -> Dict[str, Any]:
    """Merges ``changes`` into ``status.json``, atomically."""
    status = {**read_status(folder), **changes, "host": socket.gethostname(), "pid": os.getpid()}
    write_text_atomically(folder / STATUS_FILE, json.dumps(status, indent=1))
    return status


class HeldError(RuntimeError):
    """Another job holds the run folder."""


@contextmanager
def held(folder: Path) -> Iterator[None]:
    """Holds ``folder`` for this job (an exclusive flock on ``.lock``, released by the
    system if the job dies); raises ``RuntimeError`` naming the holder if another job has it."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK_FILE, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.seek(0)
            holder = lock.read().strip() or "another job"
            raise HeldError(f"{folder} is being run by {holder}: this job stops; run it again once that one "
                            "has ended (finished steps are skipped)") from None
        lock.seek(0)
        lock.truncate()
        lock.write(f"pid {os.getpid()} on {socket.gethostname()} since {time.strftime('%Y-%m-%d %H:%M:%S')}")
        lock.flush()
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


class AttemptCosts(Callback):
    """At each checkpoint, the attempt's wall and CPU seconds so far into ``status.json``
    (``<step>_attempt``), so that a killed attempt's cost is counted when the run resumes."""

    def __init__(self, folder: Path, step_name: str):
        super().__init__()
        self.folder, self.step_name = folder, step_name
        self.start, self.cpu_start = time.perf_counter(), time.process_time()

    def on_state_dict(self, state_dict: Dict[str, Any]) -> None:
        write_status(self.folder, **{f"{self.step_name}_attempt": {
            "wall_s": time.perf_counter() - self.start, "cpu_s": time.process_time() - self.cpu_start}})


def resumable_experiment(cfg: DictConfig, task: str, restore: Optional[Path], folder: Path) -> ResumableExperiment:
    """The run's experiment, as ``benchmarl.run`` builds it, checkpointing every
    ``reproduce.checkpoint_frames`` frames, restored from ``restore`` if given."""
    every = cfg.reproduce.checkpoint_frames
    check_option("reproduce.checkpoint_frames", every, "frames")
    algorithm_config = load_algorithm_config_from_hydra(cfg.algorithm)
    config = load_experiment_config_from_hydra(cfg.experiment)
    config.checkpoint_interval = checkpoint_interval(every, config.collected_frames_per_batch(algorithm_config.on_policy()))
    config.restore_file = None if restore is None else str(restore)
    return ResumableExperiment(
        task=load_task_config_from_hydra(cfg.task, task),
        algorithm_config=algorithm_config,
        model_config=load_model_config_from_hydra(cfg.model),
        critic_model_config=load_model_config_from_hydra(cfg.critic_model),
        seed=cfg.seed,
        config=config,
        callbacks=[*profile_of(task).callbacks(), ResumedState(), AttemptCosts(folder, "train")],
    )


def readable_resume_point(folder: Path) -> Optional[Path]:
    """:func:`resume_point`, with a checkpoint that cannot be read set aside beside the run
    folder's record (``<name>.damaged``, named) and the run started again, saying so (only
    the newest checkpoint is kept, so there is none before it)."""
    restore = resume_point(folder)
    if restore is None:
        return None
    try:
        load_checkpoint(restore, fix="set aside")
    except CheckpointError as error:
        aside = folder / f"{restore.name}.damaged"
        restore.replace(aside)
        print(f"[reproduce] {error.args[0].split(': set aside')[0]}: set aside as {aside}; the run starts again "
              "from nothing (only the newest checkpoint is kept)", flush=True)
        write_status(folder, damaged_checkpoints=[*read_status(folder).get("damaged_checkpoints", []), str(aside)])
        return resume_point(folder)  # removes the experiment folder left without a checkpoint
    return restore


def train(cfg: DictConfig, folder: Path) -> Dict[str, Any]:
    """Trains (or, with nothing to train, evaluates once) the run, resuming from its newest
    checkpoint if a killed attempt left one; returns status fields."""
    task = HydraConfig.get().runtime.choices.task
    restore = readable_resume_point(folder)
    if restore is not None:
        print(f"[reproduce] resuming from {restore} ({checkpoint_frames(restore):,} frames)", flush=True)
        resumed = [*read_status(folder).get("resumed_from", []), {"checkpoint": str(restore), "at": time.time()}]
        write_status(folder, resumed_from=resumed)
    experiment = resumable_experiment(cfg, task, restore, folder)
    trains = any(experiment.optimizers[group] for group in experiment.group_map)
    if trains:
        experiment.run()
    else:
        experiment.evaluate()
    experiment.close()
    # BenchMARL's total_time: the iterations' seconds over every attempt of a resumed run
    return {"trained": trains, "frames": experiment.total_frames, "experiment": str(experiment.folder_name),
            "iterations_s": experiment.total_time}


def team_size_settings(cfg: DictConfig) -> Dict[str, Any]:
    """What decides a team-size evaluation's results beside the run: sizes, episodes, seed."""
    task = HydraConfig.get().runtime.choices.task
    sizes = [int(s) for s in (cfg.reproduce.team_sizes or profile_of(task).eval_team_sizes)]
    return {"sizes": sizes, "episodes": int(cfg.reproduce.episodes), "seed": 1000 + int(cfg.seed)}


def recorded_team_size_settings(folder: Path, status: Dict[str, Any]) -> Optional[Dict[str, Any]]:
    """The settings a finished team-size evaluation was done with: its record, or, for one
    recorded before settings were, what its ``team_sizes.json`` holds."""
    if "team_sizes_settings" in status:
        return status["team_sizes_settings"]
    results = folder / "team_sizes.json"
    if not results.is_file():
        return None
    metrics = json.loads(results.read_text())["metrics"]
    episodes = {stats["n"] for row in metrics.values() for stats in row.values()}
    return {"sizes": sorted(int(s) for s in metrics), "episodes": episodes.pop() if len(episodes) == 1 else None,
            "seed": status.get("team_sizes_seed")}


def team_sizes(cfg: DictConfig, folder: Path) -> Dict[str, Any]:
    """The final policy at each team size -> ``<folder>/team_sizes.{json,csv,png}``."""
    settings = team_size_settings(cfg)
    status = read_status(folder)
    # a run that trained nothing (Solo, Random policy) is rebuilt from its overrides alone
    checkpoint = latest_checkpoint(Path(status["experiment"])) if status["trained"] else None
    overrides, config_name = run_overrides(Path(status["experiment"]))
    title = HydraConfig.get().job.override_dirname

    def write(partial):  # after each size: a stopped evaluation keeps the finished ones
        write_results({**partial, "source": str(checkpoint or overrides)}, folder, title=title)

    evaluate_team_sizes(
        overrides, checkpoint, settings["sizes"], settings["episodes"], seed=settings["seed"], config_name=config_name,
        finished=write,
    )
    return {"team_sizes_settings": settings}


def step(folder: Path, name: str, action, settings: Optional[Dict[str, Any]] = None,
         recorded=lambda folder, status: None) -> bool:
    """Runs one step unless ``status.json`` records it done with these ``settings`` (as
    ``recorded`` reads them; a step done with others is done again, saying so); records
    state, wall and CPU time summed over its attempts. Returns whether the step is done
    (``False``: it failed, recorded and printed)."""
    status = read_status(folder)
    costs = {"wall_s": 0.0, "cpu_s": 0.0, "attempts": 0}
    machines = []  # the machine of each attempt started at these settings, killed ones included
    if status.get(f"{name}_done"):
        done_with = recorded(folder, status)
        if settings is None or done_with == settings:
            print(f"[reproduce] {name} done before, skipped: {folder}", flush=True)
            return True
        changed = ", ".join(f"{k}: {(done_with or {}).get(k)!r} there, {v!r} now" for k, v in settings.items()
                            if (done_with or {}).get(k) != v)
        print(f"[reproduce] {name} was done with other settings ({changed}): done again: {folder}", flush=True)
    else:
        costs = dict(status.get(f"{name}_earlier") or costs)
        machines = list(status.get(f"{name}_machines") or [])
        killed = status.get(f"{name}_attempt")  # an attempt killed after a checkpoint: its cost so far
        if killed:
            costs = {"wall_s": costs["wall_s"] + killed["wall_s"], "cpu_s": costs["cpu_s"] + killed["cpu_s"],
                     "attempts": costs["attempts"] + 1}
    machines.append(machine_facts())
    write_status(folder, state=f"running {name}", started=time.time(), failed_step=None, error=None, traceback=None,
                 **{f"{name}_done": False, f"{name}_earlier": costs, f"{name}_attempt": None,
                    f"{name}_machines": machines})
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        fields = action() or {}
    except Exception as error:
        write_status(folder, state="failed", failed_step=name, error=f"{type(error).__name__}: {error}",
                     traceback=traceback.format_exc(limit=8))
        print(f"[reproduce] {name} FAILED: {folder}: {type(error).__name__}: {error}", flush=True)
        return False
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    write_status(folder, state="done", **{
        f"{name}_done": True, f"{name}_wall_s": wall + costs["wall_s"], f"{name}_cpu_s": cpu + costs["cpu_s"],
        f"{name}_attempts": costs["attempts"] + 1, f"{name}_attempt": None}, **fields)
    print(f"[reproduce] {name} done in {wall:.0f} s: {folder}", flush=True)
    return True


def run_steps(cfg: DictConfig, folder: Path) -> bool:
    """The run's steps under its folder's lock; whether all of them are done."""
    try:
        with held(folder):
            done = step(folder, "train", lambda: train(cfg, folder))
            if done and cfg.reproduce.figure in TEAM_SIZES_FIGURES:
                done = step(folder, "team_sizes", lambda: team_sizes(cfg, folder), team_size_settings(cfg),
                            recorded_team_size_settings)
            return done
    except (HeldError, StatusError) as error:  # nothing of the run is touched
        print(f"[reproduce] {error}", flush=True)
        return False


@hydra.main(version_base=None, config_path="pkg://benchmarl.conf", config_name="reproduce")
def job(cfg: DictConfig) -> None:
    try:
        check_reproduce(OmegaConf.to_container(cfg.reproduce, resolve=True))
    except ValueError as error:
        raise SystemExit(f"[reproduce] {error}") from None
    torch.set_num_threads(int(cfg.reproduce.threads))
    folder = Path(HydraConfig.get().runtime.output_dir)
    print(f"[reproduce] {folder}", flush=True)
    # a sweep goes on past a failed run (the sweep scripts check the records after it); one run exits non-zero
    if not run_steps(cfg, folder) and HydraConfig.get().mode != RunMode.MULTIRUN:
        raise SystemExit(1)


if __name__ == "__main__":
    # run as the package's module, not as __main__: a launcher's worker process (joblib's,
    # submitit's) pickles the job's objects, and a class of __main__ cannot be pickled there
    from benchmarl_mates.reproduce import job as packaged

    packaged.job()
