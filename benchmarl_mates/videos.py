"""Whether a BenchMARL logger can write the evaluation video in this environment
(``experiment.render=true``), and the one line that says what to install or set where it
cannot: each logger's video path needs its own library, and a missing one either stops the
run at its first evaluation (the CSV logger) or drops the video without a word (torch's
TensorBoard writer prints one line).

- ``csv``: TorchRL 0.11's CSV logger writes an mp4 through ``torchvision.io.write_video``,
  which torchvision 0.26 and later no longer have (0.29.1 is pinned): videos come back with
  torch 2.10.0 and torchvision 0.25.0 (README, "Videos").
- ``wandb``: 0.18 (the ``[video]`` extra) encodes with moviepy 1 (``moviepy.editor``) and
  imageio; offline, it writes the mp4 into the run folder
  (``<run>/wandb/offline-run-*/files/media/videos/eval/``).
- ``tensorboard``: torch's writer needs the same ``moviepy.editor`` (moviepy 2 has none).
"""
from __future__ import annotations

import importlib.util
import netrc
import os
from typing import Optional

from benchmarl.environments import task_config_registry

#: what a user installs for videos beside this package (pyproject.toml's extra)
VIDEO_EXTRA = "pip install -c constraints.txt 'benchmarl-mates[video]'"
#: the overrides that log the video with wandb, offline, into the run folder
OFFLINE_WANDB = "experiment.loggers=[wandb] +experiment.wandb_extra_kwargs.offline=true"


#: BenchMARL's loggers -> the library each imports when the run sets it up
LOGGER_LIBRARIES = {"wandb": "wandb", "tensorboard": "tensorboard", "mlflow": "mlflow"}


def logger_problem(logger: str) -> Optional[str]:
    """Why BenchMARL's ``logger`` would stop the run at its set-up here (its library is not
    installed), with the fix; ``None`` where it can start."""
    library = LOGGER_LIBRARIES.get(logger)
    if library is None or _installed(library):
        return None
    return f"{logger} is not installed, so BenchMARL's logger stops the run: pip install {library}, or drop it"


def render_problem(task_name: str, task_config: dict) -> Optional[str]:
    """Why ``experiment.render=true`` writes no video on this task (its BenchMARL task says it
    has no render, ``Task.has_render``, and BenchMARL then skips rendering without a word);
    ``None`` where it renders, or where the task asks its environment (not known before one is built)."""
    task = task_config_registry.get(task_name)
    if task is None:
        return None
    try:
        renders = task.get_task(task_config).has_render(None)
    except Exception:  # a task that asks its environment: BenchMARL's own say at the first evaluation
        return None
    return None if renders else f"{task_name} has no render (its Task.has_render is False), so no video is written"


def wandb_login_problem(offline: bool) -> Optional[str]:
    """Why BenchMARL's wandb logger would stop at its start (online, with no login to use:
    no ``WANDB_API_KEY``, no ``~/.netrc`` entry for api.wandb.ai, ``WANDB_MODE`` not offline),
    with the fix; ``None`` where it can log (offline, or a login is there)."""
    if offline or os.environ.get("WANDB_MODE") in ("offline", "disabled", "dryrun") or os.environ.get("WANDB_API_KEY"):
        return None
    try:
        if netrc.netrc().authenticators("api.wandb.ai"):
            return None
    except (OSError, netrc.NetrcParseError):
        pass
    return ("wandb logs online and finds no login here (WANDB_API_KEY, wandb login), so BenchMARL's logger would stop "
            "the run: log offline into the run folder (+experiment.wandb_extra_kwargs.offline=true, or WANDB_MODE=offline), "
            "or wandb login")


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:  # a parent package that is missing
        return False


def video_problem(logger: str) -> Optional[str]:
    """Why ``logger`` cannot write an evaluation video here, with the fix; ``None`` where it can
    (or for a logger whose video path this package does not know: BenchMARL's own say)."""
    if logger == "csv":
        import torchvision.io

        if hasattr(torchvision.io, "write_video"):
            return None
        return (f"the csv logger writes its video through torchvision.io.write_video, which torchvision "
                f"{torchvision.__version__} no longer has (the run would stop at its first evaluation). For videos, "
                f"{VIDEO_EXTRA} and log them offline with wandb: {OFFLINE_WANDB} (an mp4 per evaluation in the run "
                "folder); or torch 2.10.0 with torchvision 0.25.0 (README, Videos); else experiment.render=false, or "
                "experiment=mates")
    if logger == "wandb":
        missing = [m for m in ("moviepy.editor", "imageio") if not _installed(m)]
        if not missing:
            return None
        return (f"wandb encodes the video with moviepy 1 (moviepy.editor) and imageio, and {' and '.join(missing)} "
                f"{'is' if len(missing) == 1 else 'are'} not installed (the run would stop at its first evaluation): "
                f"{VIDEO_EXTRA}, or set experiment.render=false")
    if logger == "tensorboard":
        if _installed("moviepy.editor"):
            return None
        return ("torch's TensorBoard writer encodes the video with moviepy 1 (moviepy.editor), not installed here, and "
                "without it drops the video with one printed line: log videos with wandb instead "
                f"({VIDEO_EXTRA}, then {OFFLINE_WANDB}), or pip install 'moviepy<2', or set experiment.render=false")
    return None
