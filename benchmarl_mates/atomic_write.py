"""Atomic writes of user data (checkpoints, caches, status and result files).

The data go to a scratch file beside the target, named with this process' pid so that
concurrent writers never share one, which then replaces the target in one rename: a reader
sees the old file or the new one, never half of one. A failed write removes its scratch.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Union

import torch

PathLike = Union[str, os.PathLike]


def replace_atomically(path: PathLike, write: Callable[[Path], None]) -> None:
    """``write(scratch)`` and rename the scratch file over ``path``."""
    path = Path(path)
    scratch = path.with_name(f"{path.name}.tmp{os.getpid()}")
    try:
        write(scratch)
        scratch.replace(path)
    finally:
        scratch.unlink(missing_ok=True)


def write_text_atomically(path: PathLike, text: str) -> None:
    replace_atomically(path, lambda scratch: scratch.write_text(text))


def save_atomically(data: Any, path: PathLike) -> None:
    """``torch.save(data, path)``, atomically (load it back with ``weights_only=True``)."""
    replace_atomically(path, lambda scratch: torch.save(data, scratch))
