"""Hydra job callback that checks the method, the algorithm and the task config before
BenchMARL builds the environment.

BenchMARL builds the environment first thing in ``Experiment``, before any model or
algorithm code runs, so a team size of 0 would otherwise stop in a bare VMAS assertion,
and a method under an algorithm it has no meaning for in a model's error.
"""
from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from benchmarl_mates.algorithms.task_fit import check_algorithm_task
from benchmarl_mates.methods import check_method_algorithm, METHODS
from benchmarl_mates.option_checks import check_option
from benchmarl_mates.plan import plan_of, RunPlan, write_plan
from benchmarl_mates.prerequisites.step import check_restore_file
from benchmarl_mates.tasks.registry import check_task_config
from benchmarl_mates.videos import logger_problem, render_problem, video_problem, wandb_login_problem


def check_job_task(config: DictConfig) -> RunPlan:
    """The method under the algorithm, the algorithm on the task (for this package's
    methods), then the task's profile check on ``task.*``, of a job config (with its
    ``hydra`` node), the seed, and the run's plan (``plan.py``): its option checks, and an
    option nothing reads refused (said, in a reproduce job: a sweep sets some for every method)."""
    choices = config.hydra.runtime.choices
    check_method_algorithm(choices.model, choices.algorithm)
    if choices.model in METHODS and not choices.model.startswith("layers/"):
        check_algorithm_task(choices.algorithm, choices.task)
    check_task_config(choices.task, OmegaConf.to_container(config.task, resolve=True))
    check_save_folder(config.experiment.get("save_folder"))
    check_runs_here(config.experiment, choices.task, OmegaConf.to_container(config.task, resolve=True))
    for node in ("model", "critic_model"):
        if node in config:
            check_class_names(node, config[node])
    if "seed" in config:  # BenchMARL seeds numpy and torch with it first thing in Experiment
        check_option("seed", config.seed, "seed")
    plan = plan_of(config)
    check_restored_config(config, plan)
    if "reproduce" not in config:
        plan.refuse_unread()
        return plan
    for option, why in plan.unread().items():  # a sweep gives some settings to every method
        print(f"[benchmarl-mates] {option}={plan.values[option]}: not read by this run ({why}); the figures leave "
              "it out of the method's name", flush=True)
    return plan


def check_runs_here(experiment: DictConfig, task: str, task_config: dict) -> None:
    """Refuses, before anything trains, an experiment this environment would stop at a logger's
    set-up or its first evaluation, or whose rendering writes nothing (``videos.py``): a logger
    whose library is not installed (BenchMARL's default ``[csv, wandb]`` without wandb), wandb
    online with no login, ``render: true`` on a task without a render or with a logger that
    cannot write the evaluation video here."""
    fix = "or experiment=mates, this package's runnable defaults"
    loggers = list(experiment.get("loggers") or [])
    for logger in loggers:
        problem = logger_problem(logger)
        if problem:
            raise ValueError(f"experiment.loggers={loggers}: {problem} (experiment.loggers=[csv]), {fix}.")
    if "wandb" in loggers:
        problem = wandb_login_problem(bool((experiment.get("wandb_extra_kwargs") or {}).get("offline")))
        if problem:
            raise ValueError(f"experiment.loggers={loggers}: {problem}, {fix}.")
    if experiment.get("render") and experiment.get("evaluation"):
        problem = render_problem(task, task_config)
        if problem:
            raise ValueError(f"experiment.render=true: {problem}: set experiment.render=false.")
        for logger in loggers:
            problem = video_problem(logger)
            if problem:
                raise ValueError(f"experiment.render=true with experiment.loggers={loggers}: {problem}.")


#: what a restored run must share with the run it continues (BenchMARL continues it in that run's folder)
RESTORED_NODES = ("seed", "task", "algorithm", "model", "critic_model")


def check_restored_config(config: DictConfig, plan: RunPlan) -> None:
    """Refuses ``experiment.restore_file`` of a run composed with another seed, task,
    algorithm or model settings than this one (its ``.hydra/config.yaml``, up to 3 folders
    above its experiment folder), before BenchMARL rewrites that folder's ``config.pkl`` and
    continues there: it would write this run's records into the other run's folder. Where the
    run builds on a prerequisite run (the plan's ``prerequisite_runs``), whose cache key holds
    the experiment's settings, those must be the restored run's too (another
    ``experiment.max_n_frames`` is another solo phase than the one its weights came from)."""
    restore = config.experiment.get("restore_file")
    if not restore:
        return
    folder = check_restore_file(str(restore)).resolve().parent.parent
    records = [p / ".hydra" / "config.yaml" for p in [folder, *folder.parents][:4]]
    record = next((r for r in records if r.is_file()), None)
    if record is None:  # not a Hydra run: the algorithm config's step checks what its folder's name tells
        return
    theirs, ours = OmegaConf.load(record), config

    def plain(node, key):
        value = node.get(key, 0 if key == "seed" else None)
        value = OmegaConf.to_container(value, resolve=True) if isinstance(value, DictConfig) else value
        if key == "algorithm" and isinstance(value, dict):  # what its prerequisites are: compared by their records
            value = {k: v for k, v in value.items() if k not in ("solo", "expert")}
        return value

    try:
        differ = [k for k in RESTORED_NODES if plain(theirs, k) != plain(ours, k)]
        if plan.prerequisite_runs:
            mine, recorded = plain(ours, "experiment"), plain(theirs, "experiment")
            differ += [f"experiment.{k}" for k in sorted(set(mine) | set(recorded))
                       if k != "restore_file" and mine.get(k) != recorded.get(k)]
    except Exception as error:  # an interpolation of the record that does not resolve alone
        raise ValueError(f"experiment.restore_file={restore}: its run's record {record} cannot be read ({error}); "
                         "restore it, or leave experiment.restore_file unset.") from None
    if differ:
        pin = ""
        if any(k.startswith("experiment.") for k in differ):
            kinds = " and ".join(f"{k}.checkpoint=" for k in plan.prerequisite_runs)
            pin = (f" (the {' and '.join(plan.prerequisite_runs)} run's cache key holds the experiment's settings: to "
                   f"continue with other ones, give the checkpoint it recorded, {kinds}<its prerequisites.json's path>)")
        raise ValueError(
            f"experiment.restore_file={restore} is a checkpoint of a run composed with another "
            f"{', '.join(differ)} (its record {record}): BenchMARL would continue that run in its folder {folder} with "
            f"this run's settings and records. Restore it with the settings it was trained with{pin}, or leave "
            "experiment.restore_file unset.")


def check_class_names(node: str, model: DictConfig) -> None:
    """Refuses a ``<node>.*_class`` that names no importable class (BenchMARL imports each
    ``*_class`` field of a model config by its dotted name, in torch's words otherwise)."""
    for key, value in model.items():
        if not str(key).endswith("class") or value is None:
            continue
        module, _, name = str(value).rpartition(".")
        try:
            found = getattr(importlib.import_module(module), name, None) if module else None
        except ImportError:
            found = None
        if not isinstance(found, type):
            raise ValueError(f"{node}.{key}={value}: no such class (a dotted name of an importable class is needed); "
                             f"e.g. {node}.{key}=torch.nn.Tanh.")


def check_save_folder(save_folder) -> None:
    """Refuses an ``experiment.save_folder`` that is not a folder: BenchMARL makes the run's
    folder inside it without its parents, in a bare ``FileNotFoundError``."""
    if save_folder is None:
        return
    path = Path(str(save_folder)).expanduser()
    if not path.is_dir():
        what = "is a file" if path.exists() else "does not exist"
        raise ValueError(
            f"experiment.save_folder={save_folder} {what}: BenchMARL makes each run's folder inside it, not the "
            f"folder itself. Create it first (mkdir -p {save_folder}), or leave it unset (the Hydra job's folder).")


class TaskConfigCheck(Callback):
    """``on_job_start``: :func:`check_job_task`, then the run's plan written beside its
    ``.hydra`` record (``plan.json``). Hydra turns a callback's exceptions into warnings and
    goes on, so a failed check ends the job with its message (SystemExit)."""

    def on_job_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            plan = check_job_task(config)
        except (ValueError, OSError) as error:
            raise SystemExit(f"benchmarl_mates: {error}") from error
        write_plan(plan, config.hydra.runtime.output_dir)  # beside the job's .hydra record
