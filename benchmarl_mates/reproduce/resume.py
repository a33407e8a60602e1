"""Runs that survive a kill: a reproduce job checkpoints its experiment every N frames, and
a rerun of a killed job resumes from the newest checkpoint (BenchMARL's ``restore_file``),
so a sweep longer than a sitting, or a SLURM job past its time limit (requeued by
submitit, ``hydra.launcher.max_num_timeout``), loses at most N frames.

- :class:`ResumableExperiment`: each checkpoint is written atomically, then the older
  ones of the run are removed, so the run folder holds one (ISAC's hold the replay buffer).
- :class:`ResumedState`: what BenchMARL's checkpoint leaves out or its logs repeat on a
  restore: the optimizers' state is saved and restored, the marl-eval json keeps the
  evaluations up to the checkpoint, the csv scalars lose the iterations after it.
- :func:`resume_point`: the newest checkpoint of a run folder, after removing what a kill
  left behind (a save's scratch file, an experiment folder with no checkpoint yet).
"""
from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any, Dict, List, Optional

from benchmarl.experiment import Experiment
from benchmarl.experiment.callback import Callback

from benchmarl_mates.atomic_write import save_atomically, write_text_atomically

#: where a BenchMARL experiment keeps its checkpoints, inside its folder
CHECKPOINTS = "checkpoints/checkpoint_*.pt"
#: the entry of a checkpoint holding the optimizers' state (BenchMARL's has none)
OPTIMIZERS_KEY = "mates_optimizers"


def checkpoint_frames(path: Path) -> int:
    """The frames of ``checkpoint_<frames>.pt``."""
    return int(path.stem.rsplit("_", 1)[-1])


def checkpoint_interval(frames: int, batch: int) -> int:
    """``frames`` rounded up to whole batches of ``batch`` frames (BenchMARL's requirement);
    0 stays 0 (no checkpoints during training)."""
    return math.ceil(frames / batch) * batch


class ResumableExperiment(Experiment):
    """BenchMARL's :class:`~benchmarl.experiment.Experiment` with crash-safe checkpoints.

    Subclassed because BenchMARL's ``_save_experiment`` deletes the previous checkpoint
    before it writes the next one in place: a kill while saving would leave none."""

    def _save_experiment(self) -> None:
        folder = self.folder_name / "checkpoints"
        folder.mkdir(parents=False, exist_ok=True)
        newest = folder / f"checkpoint_{self.total_frames}.pt"
        save_atomically(self.state_dict(), newest)
        for older in folder.glob("checkpoint_*.pt"):
            if older != newest:
                older.unlink()


class ResumedState(Callback):
    """Saves the optimizers' state with each checkpoint; on a restore, loads it and mends
    the logs (see the module docstring)."""

    def on_state_dict(self, state_dict: Dict[str, Any]) -> None:
        state_dict[OPTIMIZERS_KEY] = {
            group: {name: optimizer.state_dict() for name, optimizer in optimizers.items()}
            for group, optimizers in self.experiment.optimizers.items()
        }

    def on_load_state_dict(self, state_dict: Dict[str, Any]) -> None:
        for group, optimizers in state_dict.get(OPTIMIZERS_KEY, {}).items():
            for name, state in optimizers.items():
                self.experiment.optimizers[group][name].load_state_dict(state)
        state = state_dict["state"]
        self._keep_evaluations(state["total_frames"])
        self._keep_scalars(state["n_iters_performed"])

    def _keep_evaluations(self, frames: int) -> None:
        """The marl-eval json's evaluations of at most ``frames`` frames into the writer
        (BenchMARL's starts empty and would overwrite the file at the next evaluation)."""
        writer = self.experiment.logger.json_writer
        if writer is None or not writer.path.is_file():
            return
        (environment,) = writer.data
        (task,) = writer.data[environment]
        (algorithm,) = writer.data[environment][task]
        (seed,) = writer.data[environment][task][algorithm]
        saved = json.loads(writer.path.read_text())
        steps = saved.get(environment, {}).get(task, {}).get(algorithm, {}).get(seed, {})
        kept = {k: v for k, v in steps.items() if k.startswith("step_") and v.get("step_count", math.inf) <= frames}
        writer.run_data.update(kept)
        best: Dict[str, List[float]] = {}
        for values in kept.values():
            for metric, episodes in values.items():
                if isinstance(episodes, list) and episodes:
                    best[metric] = [max([max(episodes), *best.get(metric, [])])]
        writer.run_data["absolute_metrics"] = best
        write_text_atomically(writer.path, json.dumps(writer.data, indent=4))

    def _keep_scalars(self, iterations: int) -> None:
        """Each csv scalar's rows of the first ``iterations`` iterations (the logger appends)."""
        folder = Path(self.experiment.folder_name)
        for scalar in folder.glob("*/scalars/*.csv"):
            rows = [r for r in scalar.read_text().splitlines() if r and int(r.split(",", 1)[0]) < iterations]
            write_text_atomically(scalar, "".join(f"{r}\n" for r in rows))


def resume_point(folder: Path) -> Optional[Path]:
    """The newest checkpoint of the run in ``folder`` (a reproduce job's run folder, which
    holds one BenchMARL experiment folder), or ``None`` to start afresh. Removed first: the
    scratch files of a save that was killed, and experiment folders without a checkpoint
    (a start killed before its first one), each named."""
    for scratch in folder.glob(f"*/{CHECKPOINTS}.tmp*"):
        scratch.unlink()
    for experiment in sorted(p.parent for p in folder.glob("*/config.pkl")):
        if not any(experiment.glob(CHECKPOINTS)):
            print(f"[reproduce] removing {experiment}: a start killed before its first checkpoint", flush=True)
            shutil.rmtree(experiment)
    found = sorted(folder.glob(f"*/{CHECKPOINTS}"), key=checkpoint_frames)
    if len({p.parent.parent for p in found}) > 1:
        raise RuntimeError(
            f"{folder} holds checkpoints of several experiments ({sorted({str(p.parent.parent) for p in found})}): "
            "keep the one to resume (or none, to start afresh) and run the job again."
        )
    return found[-1] if found else None
