"""Team-size evaluation (the paper's Fig. 3 and 4): a run's final policy, unchanged, at
each team size, on held-out seeds, deterministic actions; mean and 95% confidence
interval of the task's metrics per size, written as JSON, CSV and PNG.

    python -m benchmarl_mates.evaluate <experiment folder or checkpoint> [--n-agents 2 4 8 12 16]
        [--episodes 30] [--seed 1000] [--out <folder>] [--device cpu]
    python -m benchmarl_mates.evaluate --overrides algorithm=ippo model=solo task=vmas/navigation

How a policy trained with N agents runs with M: the run's Hydra overrides (its
``.hydra/overrides.yaml``) are composed again with ``task.<team size>=M``, which builds
the same method at M agents; its prerequisite checkpoints and outside networks
(``prerequisites.json``: solo, expert, ``solo.policy``) are passed back, each first compared
with its recorded digest, and the rebuilt run's inputs are compared with the recorded ones.
Nothing trains (a solo phase the rebuild would need is refused); then every loss state dict
of the checkpoint is loaded into it. The policies are parameter-shared (``share_params``), so no tensor's
shape depends on the team size and the load is exact (a policy with one network per agent
is refused). ``--overrides`` builds a method that needs no training run (Solo, Random
policy) from scratch at each size.

Before any size is evaluated, each is placed once: the task's environment is built at
that size and reset, within ``PLACEMENT_TIMEOUT_S`` seconds (VMAS re-draws positions until
its agents fit, forever when they cannot); a size that cannot be placed stops the run
naming it. Each size's results are written as soon as it finishes.
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import signal
import tempfile
import threading
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import torch
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from tqdm import tqdm

from benchmarl.experiment import Experiment

from benchmarl_mates import arguments
from benchmarl_mates.digests import ChangedInputError, check_content
from benchmarl_mates.plan import given_options, plan_of, read_plan
from benchmarl_mates.prerequisites.record import (
    CHECKPOINT_KINDS, compare_inputs, GIVEN_CHECKPOINTS, MADE_BY_THE_RUN, PREREQUISITES_FILE, read_prerequisites,
)
from benchmarl_mates.prerequisites.run import algorithm_name, training_forbidden, TrainingForbidden
from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.checkpoints import CheckpointError, load_checkpoint
from benchmarl_mates.compose import compose_config, experiment_from_overrides
from benchmarl_mates.intervals import mean_ci95
from benchmarl_mates.losses import DESCRIPTIONS
from benchmarl_mates.metrics import held_out_metrics
from benchmarl_mates.override_hints import path_override
from benchmarl_mates.tasks.registry import profile_of

#: overrides an evaluation replaces: team size, folders, loggers, prerequisite checkpoints
_REPLACED = re.compile(r"^\+?(task\.(n_agents|num_agents)|experiment\.(save_folder|loggers|create_json)|"
                       r"solo\.checkpoint|expert\.checkpoint|hydra\..*|reproduce\..*)=")
#: the run's device overrides: kept (a run is rebuilt on its own devices) unless --device replaces them
_DEVICES = re.compile(r"^\+*experiment\.(sampling|train|buffer)_device=")


def on_device(overrides: List[str], device: Optional[str]) -> List[str]:
    """The run's ``overrides`` rebuilt on its own devices (``device=None``), or with the
    sampling, training and buffer devices all ``device``."""
    if device is None:
        return list(overrides)
    return [o for o in overrides if not _DEVICES.match(o)] + [
        f"experiment.{d}_device={device}" for d in ("sampling", "train", "buffer")]


#: seconds a team size may take to be placed (its environment built and reset) before it is refused
PLACEMENT_TIMEOUT_S = 60


class PlacementError(ValueError):
    """A team size the task cannot place."""


def _raise_timeout(signum, frame):
    raise TimeoutError


def check_placement(overrides: List[str], size: int, team_key: str, config_name: str = "config",
                    timeout_s: Optional[float] = None) -> None:
    """Builds the task's environment at ``size`` agents and resets it, within ``timeout_s``
    (default :data:`PLACEMENT_TIMEOUT_S`; bounded in the main thread only); raises
    :class:`PlacementError` naming the size."""
    from benchmarl.hydra_config import load_task_config_from_hydra

    timeout_s = PLACEMENT_TIMEOUT_S if timeout_s is None else timeout_s
    cfg = compose_config([*overrides, f"task.{team_key}={size}"], config_name)
    task_name = cfg.hydra.runtime.choices.task
    task = load_task_config_from_hydra(cfg.task, task_name)
    continuous = task.supports_continuous_actions() and (
        cfg.experiment.prefer_continuous_actions or not task.supports_discrete_actions()
    )
    bounded = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGALRM, _raise_timeout) if bounded else None
    if bounded:
        signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        env = task.get_env_fun(num_envs=1, continuous_actions=continuous, seed=0, device="cpu")()
        env.reset()
        env.close()
    except TimeoutError:
        raise PlacementError(
            f"team size {size}: {task_name} could not place {size} agents within {timeout_s:.0f} s "
            f"(the environment keeps re-drawing positions when its map cannot hold them): "
            "evaluate smaller team sizes (--n-agents)."
        ) from None
    except (OverflowError, ValueError, RuntimeError, AssertionError) as error:
        raise PlacementError(
            f"team size {size}: {task_name} cannot place {size} agents ({type(error).__name__}: "
            f"{str(error).splitlines()[0] if str(error) else 'no message'}): evaluate smaller team "
            "sizes (--n-agents), or a larger map."
        ) from None
    finally:
        if bounded:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)


def latest_checkpoint(source: Path) -> Path:
    """``source`` if a file, else the checkpoint of the most frames of the one run under the
    folder; a folder holding the checkpoints of several runs is refused, naming them."""
    if source.is_file():
        return source
    found = sorted(source.rglob("checkpoints/checkpoint_*.pt"), key=lambda p: int(p.stem.split("_")[-1]))
    if not found:
        raise FileNotFoundError(
            f"No checkpoints/checkpoint_<frames>.pt under {source}: point at a BenchMARL "
            "experiment folder (experiment.checkpoint_at_end=true) or at a checkpoint file."
        )
    runs = sorted({str(p.parent.parent) for p in found})
    if len(runs) > 1:
        shown = ", ".join(runs[:3]) + (f" and {len(runs) - 3} more" if len(runs) > 3 else "")
        raise ValueError(
            f"{source} holds the checkpoints of {len(runs)} runs ({shown}): give one run's folder or checkpoint."
        )
    return found[-1]


def _hydra_record(folder: Path, needs: Tuple[str, ...] = ("hydra.yaml",)) -> Path:
    """The ``.hydra`` folder of experiment folder ``folder``'s run (up to 3 levels above it), holding ``needs``."""
    for parent in [folder, *folder.parents][:4]:
        if (parent / ".hydra" / "overrides.yaml").is_file():
            missing = [f for f in needs if not (parent / ".hydra" / f).is_file()]
            if missing:
                raise FileNotFoundError(
                    f"{parent / '.hydra'} lacks {' and '.join(missing)} (Hydra writes it beside overrides.yaml): "
                    "restore them from the run's copy, or pass the run's overrides with --overrides ... instead.")
            return parent / ".hydra"
    raise FileNotFoundError(
        f"No .hydra/overrides.yaml up to 3 levels above {folder}: the run was not started "
        "through Hydra (python -m benchmarl.run or reproduce/); pass its overrides with "
        "--overrides ... instead."
    )


def training_team_size(folder: Path, team_key: str) -> int:
    """The team size experiment folder ``folder``'s run trained with (``task.<team_key>`` of
    its composed ``.hydra/config.yaml``, the task's default included)."""
    return int(OmegaConf.load(_hydra_record(folder, needs=("config.yaml",)) / "config.yaml").task[team_key])


def run_overrides(folder: Path) -> Tuple[List[str], str]:
    """The Hydra overrides and primary config name of the run of experiment folder
    ``folder`` (``.hydra`` up to 3 levels above it), with the prerequisite checkpoints it
    used (its ``prerequisites.json``); the algorithm and task as the run composed them."""
    recorded = _hydra_record(folder)
    overrides = [o for o in OmegaConf.load(recorded / "overrides.yaml") if not _REPLACED.match(o)]
    hydra = OmegaConf.load(recorded / "hydra.yaml").hydra
    config_name = hydra.job.config_name
    read_plan(recorded.parent, OmegaConf.select(hydra, "runtime.choices.model"), folder)  # where it wrote one, it must read
    # a run launched on its config's default algorithm or task: named as it composed them
    overrides += [f"{group}={hydra.runtime.choices[group]}" for group in ("algorithm", "task")
                  if not any(o.startswith(f"{group}=") for o in overrides)]
    where = folder / PREREQUISITES_FILE
    for name, record in read_prerequisites(folder).items():
        if name in CHECKPOINT_KINDS + GIVEN_CHECKPOINTS:
            setting = name if name in GIVEN_CHECKPOINTS else f"{name}.checkpoint"
            fix = (f"it is the {name} checkpoint this run was built on (recorded in {where}); the run is "
                   f"rebuilt from it, so restore the file (or train the run again)")
            if "sha256" in record:
                check_content(record["path"], record["sha256"], f"The {name} checkpoint", str(where),
                              fix[0].upper() + fix[1:] + ".")
            load_checkpoint(record["path"], fix=fix)
            overrides = [o for o in overrides if given_options([o])[0] != setting] + [path_override(setting, record["path"])]
        elif name not in MADE_BY_THE_RUN:  # an outside network, by the setting that gave it: its source as recorded
            overrides = [o for o in overrides if not o.lstrip("+").startswith(f"{name}=")] + [path_override(name, record["source"])]
    # the rebuild reads the recorded checkpoints: what only the solo phase read (solo.select, ...) its plan reads no more
    try:
        unread = plan_of(compose_config(overrides, config_name), check=False).unread()
    except (ValueError, ConfigCompositionException) as error:
        raise ChangedInputError(f"The run of {folder} does not build again from what it recorded (its .hydra folder and "
                                f"{where}): {str(error).splitlines()[0]} Restore them, or train the run again.") from None
    return [o for o in overrides if given_options([o])[0] not in unread], config_name


def rebuilt_run(overrides: List[str], config_name: str, checkpoint: Path) -> Experiment:
    """``checkpoint``'s run built again from ``overrides`` (those of :func:`run_overrides`, with
    a team size and folders), with nothing trained and every input compared with the
    recorded ones, and the checkpoint's policy loaded."""
    folder = checkpoint.parent.parent
    fix = (f"restore what the run was built on, or train the run again; {PREREQUISITES_FILE} in {folder} names "
           "every input")
    with training_forbidden(f"rebuilding the run of {checkpoint} trains nothing: its {PREREQUISITES_FILE} "
                            f"(in {folder}) names no such checkpoint; restore that file, or train the run again"):
        try:
            experiment = experiment_from_overrides(overrides, config_name)
        except (ChangedInputError, CheckpointError):
            raise
        except ValueError as error:  # a setting the records gave (run_overrides) that does not compose
            raise ChangedInputError(f"The run of {checkpoint} does not build again from what it recorded (its .hydra "
                                    f"folder and {folder / PREREQUISITES_FILE}): {error} Restore them, or train the run "
                                    "again.") from None
    compare_inputs(read_prerequisites(folder), read_prerequisites(experiment.folder_name), str(folder / PREREQUISITES_FILE),
                   fix)
    load_policy(experiment, checkpoint)
    return experiment


#: what the readers (the evaluator, the inspection) refuse a run or its records with, in one
#: line: the package's refusals (a bad option of --overrides among them) and Hydra's
REFUSALS = (PlacementError, ChangedInputError, CheckpointError, TrainingForbidden, ValueError, OSError,
            ConfigCompositionException)


class UntrainedPolicyError(ValueError):
    """``--overrides`` names a method that trains: its policy, built afresh, is untrained."""


def check_nothing_to_train(experiment: Experiment, run: str) -> None:
    """Refuses to evaluate, from its overrides alone, a method whose policy would train (its
    optimizers hold tensors, as the reproduce job tells a method that trains): built afresh it
    is an untrained adapter or network, not the method."""
    trained = sum(p.numel() for group in experiment.group_map for optimizer in experiment.optimizers[group].values()
                  for g in optimizer.param_groups for p in g["params"])
    if trained:
        experiment.close()
        raise UntrainedPolicyError(
            f"--overrides {run}: this method trains ({trained:,} trainable parameters), so built from its overrides "
            "it is untrained. Train it (python -m benchmarl.run ...) and evaluate its run folder; --overrides is for "
            "a method with nothing to train (model=solo, model=random).")


def load_policy(experiment: Experiment, checkpoint: Path) -> None:
    """Loads every group's loss state dict of ``checkpoint`` into ``experiment``; where the
    team size changed what a centralised critic or a mixer reads (MAPPO, MASAC, MADDPG,
    QMIX), their tensors cannot load, and the policy's alone are (all that acts)."""
    state = load_checkpoint(checkpoint)
    policy = f"{DESCRIPTIONS[algorithm_name(experiment.algorithm_config)].policy.params}."
    for group in experiment.group_map:
        loss, saved = experiment.losses[group], state.get(f"loss_{group}", {})
        current = loss.state_dict()
        # tensors whose shape the team size changed; the policy alone loads only where none is the policy's
        reshaped = [k for k, v in saved.items() if k in current and getattr(v, "shape", None) is not None
                    and getattr(current[k], "shape", None) is not None and v.shape != current[k].shape]
        # TensorDictParams' load ignores a missing tensor (it would keep its random values)
        missing, unexpected = sorted(set(current) - set(saved)), sorted(set(saved) - set(current))
        if missing or unexpected:
            raise CheckpointError(
                f"{checkpoint} does not hold this method's networks for group '{group}' (missing {missing[:3]}, "
                f"unexpected {unexpected[:3]}{' ...' if len(missing) > 3 or len(unexpected) > 3 else ''}): evaluate "
                "it with the method, algorithm and model it was trained with.")
        try:
            if reshaped and not any(k.startswith(policy) for k in reshaped):
                loss.load_state_dict({**current, **{k: v for k, v in saved.items() if k.startswith(policy)}})
            else:
                loss.load_state_dict(saved)
        except (KeyError, RuntimeError, ValueError) as error:
            raise CheckpointError(
                f"{checkpoint} does not load into this method at {len(experiment.group_map[group])} "
                f"agents ({type(error).__name__}: {str(error).splitlines()[0]}). Team-size "
                "evaluation needs parameter-shared policies (model.share_params / "
                "experiment.share_policy_params true) of the same method."
            ) from None


def evaluate_team_sizes(
    overrides: List[str],
    checkpoint: Optional[Path],
    sizes: Sequence[int],
    episodes: int,
    seed: int,
    device: Optional[str] = None,
    config_name: str = "config",
    finished: Optional[Callable[[Dict[str, object]], None]] = None,
) -> Dict[str, object]:
    """``{"task", "headline", "metrics": {size: {metric: {"mean", "ci95", "n", "values"}}}}``;
    every size is placed first (:func:`check_placement`); ``finished`` gets the results so far
    after each size."""
    task = next(o.split("=", 1)[1] for o in overrides if o.startswith("task="))
    profile = profile_of(task)
    if episodes < 1:
        raise ValueError(f"episodes={episodes}: evaluate at least one episode per team size (--episodes 1 or more).")
    for size in sizes:
        if size < 1:
            raise ValueError(f"team size {size}: every team needs at least one agent (--n-agents 1 or more).")
        check_placement(overrides, size, profile.team_key, config_name)
    scratch = tempfile.mkdtemp(prefix="mates_team_eval_")
    overrides = on_device(overrides, device)
    results = {}
    output = {"task": task, "headline": profile.headline, "metrics": results}
    for size in tqdm(sizes, desc="team sizes"):
        sized = [*overrides, f"task.{profile.team_key}={size}", path_override("experiment.save_folder", scratch),
                 "experiment.loggers=[]", "experiment.create_json=false"]
        if checkpoint is not None:
            experiment = rebuilt_run(sized, config_name, checkpoint)
        else:  # the evaluator trains nothing, by this door either
            run = " ".join(overrides)
            # <kind>: the run's (the solo phase is the same at every team size, R2BC's expert is not)
            with training_forbidden(f"the evaluator trains nothing: make it first with `python -m benchmarl.run {run} "
                                    f"task.{profile.team_key}={size}` (its <kind> run is then cached), or give its "
                                    "checkpoint (<kind>.checkpoint=...)"):
                experiment = experiment_from_overrides(sized, config_name)
            check_nothing_to_train(experiment, run)
        table = held_out_metrics(experiment, episodes=episodes, seed=seed)
        results[size] = {}
        for name, values in table.items():
            values = values.cpu().tolist()
            mean, ci = mean_ci95(values)
            results[size][name] = {"mean": mean, "ci95": ci, "n": len(values), "values": values}
        experiment.close()
        if finished is not None:
            finished(output)
    return output


def write_results(results: Dict[str, object], out: Path, title: str) -> None:
    """``team_sizes.json``, ``team_sizes.csv`` (size, metric, mean, ci95, n), ``team_sizes.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    write_text_atomically(out / "team_sizes.json", json.dumps(results, indent=1))
    metrics = results["metrics"]
    with open(out / "team_sizes.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["n_agents", "metric", "mean", "ci95", "n"])
        for size, row in metrics.items():
            for name, stats in row.items():
                writer.writerow([size, name, stats["mean"], stats["ci95"], stats["n"]])
    names = list(next(iter(metrics.values())))
    figure, axes = plt.subplots(1, len(names), figsize=(4 * len(names), 3.2), squeeze=False)
    sizes = list(metrics)
    for axis, name in zip(axes[0], names):
        means = [metrics[s][name]["mean"] for s in sizes]
        cis = [metrics[s][name]["ci95"] for s in sizes]
        axis.errorbar(sizes, means, yerr=cis, marker="o", capsize=3)
        axis.set_xlabel("agents")
        axis.set_title(name.replace("_", " "))
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(out / "team_sizes.png", dpi=110)
    plt.close(figure)


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarl_mates.evaluate",
        description=" ".join(__doc__.split("\n\n")[0].split()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("source", nargs="?", type=Path,
                        help="one run's experiment folder or checkpoint file (a folder of several runs is refused)")
    parser.add_argument("--overrides", nargs="+", help="benchmarl.run overrides of a method without training")
    parser.add_argument("--n-agents", type=arguments.at_least_one, nargs="+", help="team sizes, each once (default: the task's)")
    parser.add_argument("--episodes", type=arguments.at_least_one, default=30, help="held-out episodes per team size")
    parser.add_argument("--seed", type=arguments.seed, default=1000, help="held-out seed in [0, 2**32) (training uses others)")
    parser.add_argument("--out", type=arguments.output_folder, help="default: <source>/team_sizes or ./team_sizes")
    parser.add_argument("--device", type=arguments.device, help="sampling/train device this machine has (default: the run's)")
    parser.add_argument("--threads", type=arguments.at_least_one, help="torch/OpenMP threads (set to the job's cores)")
    args = parser.parse_args(argv)
    if (args.source is None) == (args.overrides is None):
        parser.error("give an experiment folder or checkpoint, or --overrides, not both")
    if args.n_agents:
        arguments.distinct(parser, "--n-agents", args.n_agents)
    if args.threads:
        torch.set_num_threads(args.threads)
    if args.source is not None:
        if not args.source.expanduser().exists():
            parser.error(f"argument source: {args.source} does not exist: give a run's experiment folder or checkpoint")
        try:
            checkpoint = latest_checkpoint(args.source.expanduser())
        except (FileNotFoundError, ValueError) as error:
            parser.error(f"argument source: {error}")
        print(f"evaluating {checkpoint}", flush=True)
        try:
            overrides, config_name = run_overrides(checkpoint.parent.parent)
        except (ChangedInputError, CheckpointError, FileNotFoundError, ValueError) as error:
            parser.error(str(error))
        out = args.out or (checkpoint.parent.parent / "team_sizes")
    else:
        checkpoint, overrides, config_name = None, list(args.overrides), "config"
        out = args.out or Path("team_sizes")
    task = next((o.split("=", 1)[1] for o in overrides if o.startswith("task=")), None)
    if task is None:
        parser.error("the overrides name no task=...")
    sizes = args.n_agents or profile_of(task).eval_team_sizes
    title = " ".join(o for o in overrides if "checkpoint=" not in o)
    source = str(checkpoint) if checkpoint else overrides

    def write(partial):
        write_results({**partial, "source": source}, out, title=title)

    try:
        results = evaluate_team_sizes(overrides, checkpoint, sizes, args.episodes, args.seed, args.device,
                                      config_name, finished=write)
    except REFUSALS as error:
        parser.error(str(error).splitlines()[0])
    headline = results["headline"]
    for size, row in results["metrics"].items():
        stats = row[headline]
        print(f"{size:4d} agents: {headline} {stats['mean']:.3f} +- {stats['ci95']:.3f} (n={stats['n']})")
    print(f"written to {out}")


if __name__ == "__main__":
    main()
