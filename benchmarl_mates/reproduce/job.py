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

``status.json`` holds the state (running, done, failed with the error), host, pid and the
wall and CPU time (this process, all its threads) of each step; ``python -m
benchmarl_mates.reproduce.progress`` reads it. A failed run is recorded and printed, not
raised, so the other runs of the sweep go on (the launchers stop a sweep at its first
exception). Torch runs on ``reproduce.threads`` threads.
"""
from __future__ import annotations

import json
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any, Dict, Optional

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from benchmarl.hydra_config import (
    load_algorithm_config_from_hydra,
    load_experiment_config_from_hydra,
    load_model_config_from_hydra,
    load_task_config_from_hydra,
)

from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.evaluate import evaluate_team_sizes, latest_checkpoint, run_overrides, write_results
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
TEAM_SIZES_FIGURES = ("fig3", "fig4")


def read_status(folder: Path) -> Dict[str, Any]:
    """The run's ``status.json`` (``{}`` if none or unreadable)."""
    try:
        return json.loads((folder / STATUS_FILE).read_text())
    except (OSError, ValueError):
        return {}


def write_status(folder: Path, **changes: Any) -> Dict[str, Any]:
    """Merges ``changes`` into ``status.json``, atomically."""
    status = {**read_status(folder), **changes, "host": socket.gethostname(), "pid": os.getpid()}
    write_text_atomically(folder / STATUS_FILE, json.dumps(status, indent=1))
    return status


def resumable_experiment(cfg: DictConfig, task: str, restore: Optional[Path]) -> ResumableExperiment:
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
        callbacks=[*profile_of(task).callbacks(), ResumedState()],
    )


def train(cfg: DictConfig, folder: Path) -> Dict[str, Any]:
    """Trains (or, with nothing to train, evaluates once) the run, resuming from its newest
    checkpoint if a killed attempt left one; returns status fields."""
    task = HydraConfig.get().runtime.choices.task
    restore = resume_point(folder)
    if restore is not None:
        print(f"[reproduce] resuming from {restore} ({checkpoint_frames(restore):,} frames)", flush=True)
        resumed = [*read_status(folder).get("resumed_from", []), {"checkpoint": str(restore), "at": time.time()}]
        write_status(folder, resumed_from=resumed)
    experiment = resumable_experiment(cfg, task, restore)
    trains = any(experiment.optimizers[group] for group in experiment.group_map)
    if trains:
        experiment.run()
    else:
        experiment.evaluate()
    experiment.close()
    # BenchMARL's total_time: the iterations' seconds over every attempt of a resumed run
    return {"trained": trains, "frames": experiment.total_frames, "experiment": str(experiment.folder_name),
            "iterations_s": experiment.total_time}


def team_sizes(cfg: DictConfig, folder: Path) -> None:
    """The final policy at each team size -> ``<folder>/team_sizes.{json,csv,png}``."""
    settings = cfg.reproduce
    status = read_status(folder)
    # a run that trained nothing (Solo, Random policy) is rebuilt from its overrides alone
    checkpoint = latest_checkpoint(Path(status["experiment"])) if status["trained"] else None
    overrides, config_name = run_overrides(Path(status["experiment"]))
    task = HydraConfig.get().runtime.choices.task
    sizes = list(settings.team_sizes or profile_of(task).eval_team_sizes)
    title = HydraConfig.get().job.override_dirname

    def write(partial):  # after each size: a stopped evaluation keeps the finished ones
        write_results({**partial, "source": str(checkpoint or overrides)}, folder, title=title)

    evaluate_team_sizes(
        overrides, checkpoint, sizes, settings.episodes, seed=1000 + cfg.seed, config_name=config_name,
        finished=write,
    )


def step(folder: Path, name: str, action) -> bool:
    """Runs one step unless ``status.json`` records it done; records state and wall time.
    Returns whether the step is done (``False``: it failed, recorded and printed)."""
    if read_status(folder).get(f"{name}_done"):
        print(f"[reproduce] {name} done before, skipped: {folder}", flush=True)
        return True
    write_status(folder, state=f"running {name}", started=time.time(), failed_step=None, error=None, traceback=None)
    start, cpu_start = time.perf_counter(), time.process_time()
    try:
        fields = action() or {}
    except Exception as error:
        write_status(folder, state="failed", failed_step=name, error=f"{type(error).__name__}: {error}",
                     traceback=traceback.format_exc(limit=8))
        print(f"[reproduce] {name} FAILED: {folder}: {type(error).__name__}: {error}", flush=True)
        return False
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    write_status(folder, state="done", **{f"{name}_done": True, f"{name}_wall_s": wall, f"{name}_cpu_s": cpu}, **fields)
    print(f"[reproduce] {name} done in {wall:.0f} s: {folder}", flush=True)
    return True


@hydra.main(version_base=None, config_path="pkg://benchmarl.conf", config_name="reproduce")
def job(cfg: DictConfig) -> None:
    torch.set_num_threads(int(cfg.reproduce.threads))
    folder = Path(HydraConfig.get().runtime.output_dir)
    print(f"[reproduce] {folder}", flush=True)
    if step(folder, "train", lambda: train(cfg, folder)) and cfg.reproduce.figure in TEAM_SIZES_FIGURES:
        step(folder, "team_sizes", lambda: team_sizes(cfg, folder))


if __name__ == "__main__":
    job()
