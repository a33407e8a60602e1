"""The cache of prerequisite runs and what they produce: where it is, and how an entry is
written without two processes clashing.

An entry is a folder ``<cache>/<kind>/<key>``. It is written into a scratch folder
``<key>.tmp<host>_<pid>`` and renamed when complete, so a reader sees a whole entry or none.
Scratch folders of processes that are gone are removed, whatever their entry, each time an
entry is looked up; a process that finds another live one writing the same entry (parallel
jobs of a sweep, hosts sharing a cache on a cluster) waits for it and then reuses its result.
Before an entry is written, the free space is checked against what it needs. A cache path
that is a file, or cannot be made, is refused naming the setting that chose it.
"""
from __future__ import annotations

import errno
import io
import os
import shutil
import socket
import tempfile
import time
from pathlib import Path
from typing import List, Optional

import torch

CACHE_VARIABLE = "BENCHMARL_MATES_CACHE"
#: a scratch folder of another host counts as alive while something in it changed this recently
REMOTE_SILENCE_S = 600
#: how often a run waiting for another process's identical run looks again
WAIT_POLL_S = 10


def default_cache_dir() -> Path:
    """``$BENCHMARL_MATES_CACHE`` or ``~/.cache/benchmarl_mates``; the variable set empty is
    refused (it would put the cache in whatever folder a run starts in)."""
    value = os.environ.get(CACHE_VARIABLE, "~/.cache/benchmarl_mates")
    if not value.strip():
        raise OSError(f"{CACHE_VARIABLE} is set but empty, which would put the cache in the folder each run starts "
                      f"in: unset it (the default ~/.cache/benchmarl_mates) or set it to a folder.")
    return Path(value).expanduser()


class _ByteCounter(io.RawIOBase):
    def __init__(self):
        self.count = 0

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        self.count += len(data)
        return len(data)


def saved_bytes(state) -> int:
    """How many bytes ``torch.save(state)`` writes (counted, not kept)."""
    counter = _ByteCounter()
    torch.save(state, counter)
    return counter.count


def cache_setting(kind: str, cache_dir: Optional[str]) -> str:
    """The setting that chose the cache: ``<kind>.cache_dir``, ``$BENCHMARL_MATES_CACHE`` or
    the default (``None`` ``cache_dir``), as the errors name it."""
    if cache_dir is not None:
        return f"{kind}.cache_dir"
    return CACHE_VARIABLE if CACHE_VARIABLE in os.environ else "the default cache"


def check_cache_dir(path: Path, setting: str, kind: str) -> None:
    """Refuses a cache ``path`` (and its ``<kind>/`` folder) that is a file, a link to nothing,
    cannot be made or cannot be written (a read-only file system included), naming
    ``setting``, the path and the fix, before any prerequisite trains."""
    fix = (f"point {setting} at a writable folder" if setting != "the default cache"
           else f"set {CACHE_VARIABLE} (or {kind}.cache_dir) to a writable folder")
    for folder in (path, path / kind):
        if folder.is_symlink() and not folder.exists():
            raise OSError(f"The {kind} cache folder {folder} ({setting}) is a link to {os.readlink(folder)}, "
                          f"which does not exist: create that folder or remove the link, or {fix}.")
        if folder.exists() and not folder.is_dir():
            raise OSError(f"The {kind} cache {folder} ({setting}) is a file, not a folder: {fix}.")
    try:
        (path / kind).mkdir(parents=True, exist_ok=True)
        probe, name = tempfile.mkstemp(dir=path / kind, prefix=".writable")  # mkdir of an existing folder writes nothing
        os.close(probe)
        os.unlink(name)
    except OSError as error:
        reason = error.strerror or str(error)
        raise type(error)(f"The {kind} cache {path} ({setting}) cannot be written ({reason}): {fix}.") from None


def is_out_of_space(error: BaseException) -> bool:
    """Whether ``error`` says the disk is full (``ENOSPC``, or torch's truncated write)."""
    return (getattr(error, "errno", None) == errno.ENOSPC or "No space left" in str(error)
            or "unexpected pos" in str(error))


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _scratch_owner() -> str:
    """This process's scratch suffix: ``<host>_<pid>`` (hosts share a cache on a cluster)."""
    return f"{socket.gethostname().replace('_', '-')}_{os.getpid()}"


def _scratch_alive(scratch: Path) -> bool:
    """Whether the process that owns ``scratch`` (``<key>.tmp<host>_<pid>``) still runs."""
    owner = scratch.name.rsplit(".tmp", 1)[1]
    host, _, pid = owner.rpartition("_")
    if not pid.isdigit():
        return False
    if host in ("", socket.gethostname().replace("_", "-")):
        return _process_alive(int(pid))
    newest = max((p.stat().st_mtime for p in scratch.rglob("*")), default=scratch.stat().st_mtime)
    return time.time() - newest < REMOTE_SILENCE_S


class CacheEntry:
    """The entry ``folder`` (``<cache_dir>/<kind>/<key>``) of a ``kind`` of prerequisite
    (``solo``, ``expert``): its scratch folders, and the fix an error names."""

    def __init__(self, folder: Path, kind: str, cache_dir: Path):
        self.folder, self.kind, self.cache_dir = folder, kind, cache_dir

    def _others_writing(self) -> List[Path]:
        own = f"{self.folder.name}.tmp{_scratch_owner()}"
        return [
            p for p in self.folder.parent.glob(f"{self.folder.name}.tmp*")
            if p.name != own and _scratch_alive(p)
        ]

    def wait_for_others(self) -> None:
        """Returns once no other live process is writing this entry."""
        others = self._others_writing() if self.folder.parent.is_dir() else []
        if others:
            print(
                f"[benchmarl-mates] {self.kind} phase: waiting for {others[0].name} (another "
                "process training the same run) to finish",
                flush=True,
            )
        while others:
            time.sleep(WAIT_POLL_S)
            others = self._others_writing()

    def clear_stale(self) -> None:
        """Removes the scratch folders of every entry of the cache whose process is gone,
        each named (a killed run leaves its scratch behind)."""
        for stale in self.cache_dir.glob("*/*.tmp*"):
            if stale.is_dir() and not _scratch_alive(stale):
                shutil.rmtree(stale, ignore_errors=True)
                print(f"[benchmarl-mates] removed {stale}: the scratch folder of a run that is gone", flush=True)

    def scratch(self) -> Path:
        """A fresh scratch folder of this process; those of dead processes are removed first."""
        parent = self.folder.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.clear_stale()
            scratch = parent / f"{self.folder.name}.tmp{_scratch_owner()}"
            shutil.rmtree(scratch, ignore_errors=True)
            scratch.mkdir()
        except OSError as error:
            raise type(error)(
                f"The {self.kind} cache {self.cache_dir} cannot be written ({error.strerror or error}): point "
                f"{CACHE_VARIABLE} (or {self.kind}.cache_dir) at a writable folder."
            ) from None
        return scratch

    def check_room(self, needed: int, scratch: Path) -> None:
        """Refuses to write an entry of about ``needed`` bytes where the disk has less free."""
        free = shutil.disk_usage(scratch).free
        if free < needed:
            raise OSError(
                f"The {self.kind} cache {self.cache_dir} has {free / 2**20:,.0f} MiB free, but the "
                f"{self.kind} run's checkpoint needs about {needed / 2**20:,.0f} MiB: free space there "
                f"or point {CACHE_VARIABLE} (or {self.kind}.cache_dir) at a folder with room."
            )

    def out_of_space(self, error: BaseException) -> OSError:
        """``error`` (the disk filled while the entry was written) as the error naming the fix."""
        return OSError(
            f"The {self.kind} cache {self.cache_dir} ran out of disk space while the "
            f"{self.kind} run was set up or wrote its files ({error}): free space there or point "
            f"{CACHE_VARIABLE} (or {self.kind}.cache_dir) at a folder with room."
        )

    def commit(self, scratch: Path) -> None:
        """Makes the complete ``scratch`` the entry (one rename). An entry trained again
        keeps the experiment folders of the one it replaces, at their paths: runs built on
        the earlier checkpoint (their ``prerequisites.json`` names it) can still be
        evaluated and inspected; ``run.json`` is the new run's."""
        if self.folder.is_dir():
            earlier = [p for p in self.folder.iterdir() if p.is_dir() and not (scratch / p.name).exists()]
            for folder in earlier:
                folder.rename(scratch / folder.name)
            if earlier:
                print(f"[benchmarl-mates] {self.kind} cache entry {self.folder} trained again: the earlier "
                      f"run{'s' if len(earlier) > 1 else ''} ({', '.join(p.name for p in earlier)}) stay there "
                      "for the runs built on them", flush=True)
        shutil.rmtree(self.folder, ignore_errors=True)
        scratch.rename(self.folder)
