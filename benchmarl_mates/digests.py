"""What a run built on, known by its content: the sha256 of a file (a solo or expert
checkpoint, an outside TorchScript network) and of a module's tensors (a factory's network as
built), recorded with the run and compared before anything reuses it.

A record is ``{"path": <absolute>, "sha256": <hex>}`` for a file, ``{"source": <factory>,
"state_sha256": <hex>}`` for a module; :func:`check_content` refuses a file whose content is
no longer the recorded one, naming the file, what it is, its record and the fix: the one
check of a recorded file, for every reader (the solo cache, the evaluator).
"""
from __future__ import annotations

import hashlib
import re
from functools import lru_cache
from pathlib import Path
from typing import Dict, Type

import torch
from torch import nn


class ChangedInputError(ValueError):
    """A file or module a run built on is not the one it recorded; the message names the fix."""


_SHA256 = re.compile(r"[0-9a-fA-F]{64}")


def is_sha256(value: object) -> bool:
    """Whether ``value`` is a sha256 as records hold it: 64 hex digits (either case)."""
    return isinstance(value, str) and _SHA256.fullmatch(value) is not None


@lru_cache(maxsize=32)
def _sha256(path: str, mtime_ns: int, size: int, inode: int, ctime_ns: int) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def missing_digest(record: str | Path, entry: str, fix: str) -> str:
    """The one sentence for a record that names an input without its sha256, whichever record
    it is (a cache entry's ``run.json``, a run's ``prerequisites.json``): refused, never taken
    by its path."""
    return (f"{record} records {entry} without a sha256 (written by an earlier version), so its content cannot be "
            f"compared with what is read now. {fix}")


def file_sha256(path: str | Path) -> str:
    """The sha256 of the file's bytes (computed once per file version: its mtime, size, inode
    and ctime; other bytes written under the same name, size and mtime change its ctime)."""
    path = Path(path).expanduser().resolve()
    stat = path.stat()
    return _sha256(str(path), stat.st_mtime_ns, stat.st_size, stat.st_ino, stat.st_ctime_ns)


def file_record(path: str | Path) -> Dict[str, str]:
    """``{"path": <absolute>, "sha256": <hex>}`` of an existing file."""
    path = Path(path).expanduser().resolve()
    return {"path": str(path), "sha256": file_sha256(path)}


def tensors_sha256(module: nn.Module) -> str:
    """The sha256 of a module's state: every tensor's name, dtype, shape and bytes, in order."""
    digest = hashlib.sha256()
    for name, tensor in module.state_dict().items():
        tensor = tensor.detach().cpu().contiguous()
        digest.update(f"{name}|{tensor.dtype}|{tuple(tensor.shape)}|".encode())
        digest.update(tensor.reshape(-1).view(torch.uint8).numpy().tobytes() if tensor.numel() else b"")
    return digest.hexdigest()


def check_content(path: str | Path, sha256: str, what: str, record: str, fix: str,
                  error: Type[ValueError] = ChangedInputError) -> None:
    """Refuses the file at ``path`` unless it holds, byte for byte, what ``record`` (the file
    that recorded it) gives as its ``sha256``: one that is gone and one with other bytes alike,
    raised as ``error``, naming ``what`` it is, the record and ``fix``."""
    path = Path(path)
    if not is_sha256(sha256):
        raise error(f"{record} holds {sha256!r} as the sha256 of {path}, which is not one (64 hex digits): the record "
                    f"was changed by hand. {fix}")
    if not path.is_file():
        raise error(f"{what} {path} that {record} records is {'not a file' if path.exists() else 'gone'}. {fix}")
    now = file_sha256(path)
    if now != sha256.lower():
        raise error(f"{what} {path} is not the file {record} records (sha256 {sha256[:12]}... recorded, {now[:12]}... "
                    f"now): it was replaced or changed since. {fix}")
