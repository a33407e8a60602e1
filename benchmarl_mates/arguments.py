"""Argument types of the package's command lines (``benchmarl_mates.evaluate``,
``benchmarl_mates.inspection``): each refuses a bad value with one line that names the flag
(argparse prefixes ``argument --<flag>:``) and says what would do."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

import torch


def at_least_one(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more, got {value}")
    return value


def seed(text: str) -> int:
    """A seed numpy's and torch's generators take: a whole number in [0, 2**32)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if not 0 <= value < 2**32:
        raise argparse.ArgumentTypeError(f"must lie in [0, 2**32) (what numpy takes), got {value}")
    return value


def device(text: str) -> str:
    """A torch device that this machine has."""
    try:
        chosen = torch.device(text)
    except RuntimeError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a torch device (e.g. cpu, cuda, cuda:1)") from None
    if chosen.type == "cuda":
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if count == 0 or (chosen.index or 0) >= count:
            raise argparse.ArgumentTypeError(f"{text}: this machine has {count} CUDA device(s); use cpu"
                                             + (f" or cuda:0..cuda:{count - 1}" if count else ""))
    elif chosen.type == "mps" and not torch.backends.mps.is_available():
        raise argparse.ArgumentTypeError(f"{text}: no MPS device here; use cpu")
    elif chosen.type not in ("cpu", "cuda", "mps"):
        raise argparse.ArgumentTypeError(f"{text}: not a device this package runs on; use cpu or cuda")
    return text


def output_folder(text: str) -> Path:
    """A folder that exists or can be made, and can be written to."""
    path = Path(text).expanduser()
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is a file: give a folder for the results")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".benchmarl_mates_write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise argparse.ArgumentTypeError(f"{path} cannot be written ({error.strerror or error}): give a writable folder") from None
    return path


def distinct(parser: argparse.ArgumentParser, flag: str, values: Sequence[int]) -> None:
    """Refuses a value given twice (``--n-agents 2 2 2``)."""
    repeated = sorted({v for v in values if list(values).count(v) > 1})
    if repeated:
        parser.error(f"argument {flag}: {', '.join(map(str, repeated))} given more than once; give each team size once")
