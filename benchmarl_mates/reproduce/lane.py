"""A finished run's own result files, copied into the repository (``reproduce/lane.sh``).

    python -m benchmarl_mates.reproduce.lane find <runs folder> <overrides...>
    python -m benchmarl_mates.reproduce.lane copy <run folder> <target folder> --commit <package commit>
    python -m benchmarl_mates.reproduce.lane finished <run folder>
    python -m benchmarl_mates.reproduce.lane commit-of <copied run folder>
    python -m benchmarl_mates.reproduce.lane drop-checkpoints <run folder>

``find`` prints the run folder whose Hydra overrides are these (the keys that name no run
folder, ``reproduce.*`` and ``scale``, left out on both sides). ``copy`` writes the run's
kilobytes into ``target``: its Hydra record (``.hydra/{config,overrides,hydra}.yaml``),
``team_sizes.json`` and ``.csv`` (fig3, fig4), its ``plan.json``, the experiment's json files (the marl-eval
evaluations: returns and task metrics; ``prerequisites.json``) under ``experiment/``,
``committed.json`` (the package commit the run ran from and its solo run's record) and,
last, ``status.json`` (state and costs), whose presence marks the copy complete. Never
checkpoints. ``commit-of`` prints the package commit a copied run ran from.
``drop-checkpoints`` deletes a finished, copied run's checkpoints (its experiment's
``checkpoints/*.pt``; the solo cache is not touched) and prints what it freed.
``benchmarl_mates.reproduce.aggregate`` reads such a folder as it reads the run itself.
"""
from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Dict, Iterable, List, Optional

import yaml

from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.digests import ChangedInputError
from benchmarl_mates.plan import PLAN_FILE
from benchmarl_mates.prerequisites.record import PREREQUISITES_FILE, read_prerequisites
from benchmarl_mates.prerequisites.run import read_record
from benchmarl_mates.reproduce.job import read_status

#: in a copied run folder: the package commit and the solo run's record
COMMITTED_FILE = "committed.json"
HYDRA_FILES = ("config.yaml", "overrides.yaml", "hydra.yaml")
TEAM_SIZE_FILES = ("team_sizes.json", "team_sizes.csv")


def _placing(overrides: Iterable[str]) -> List[str]:
    return sorted(o for o in overrides if not o.lstrip("+").startswith(("reproduce.", "scale=")))


def find_run(runs: Path, overrides: Iterable[str]) -> Optional[Path]:
    """The run folder under ``runs`` launched with ``overrides`` (``None`` if none)."""
    wanted = _placing(overrides)
    for record in sorted(runs.rglob(".hydra/overrides.yaml")):
        if _placing(yaml.safe_load(record.read_text()) or []) == wanted:
            return record.parent.parent
    return None


def solo_run_record(experiment: Path) -> Optional[Dict]:
    """The ``run.json`` of the solo phase the experiment transferred (``None``: it transferred
    none); one named in its ``prerequisites.json`` whose record is gone is refused (its
    frames would read as 0), as is one whose frames are not those the run recorded it with
    (a hand-edited one would shift Fig. 2's x axis); a checkpoint the user gave (``solo.checkpoint``, outside any
    cache entry) has no such record: its own frame counter, as recorded."""
    prerequisites = experiment / PREREQUISITES_FILE
    recorded = read_prerequisites(experiment).get("solo", {})
    solo = recorded.get("path")
    if not solo:
        return None
    if recorded.get("from_cache") is False:  # solo.checkpoint: a user's run, no cache record; its own frame counter
        return {"frames": recorded.get("frames") or 0, "checkpoint": solo}
    record = Path(solo).parent.parent.parent / "run.json"
    if not record.is_file():
        raise FileNotFoundError(f"{prerequisites} names the solo checkpoint {solo}, whose run record {record} is "
                                "gone: restore the solo cache entry (its run.json) before reading or copying this run.")
    read = read_record(record.parent)
    if "run_frames" in recorded and read.get("frames") != recorded["run_frames"]:
        raise ChangedInputError(f"{record} says its solo run trained {read.get('frames')} frames, but {prerequisites} "
                                f"recorded {recorded['run_frames']} when this run was built on it: the record was changed "
                                "since. Restore it (or the cache entry) before reading or copying this run.")
    return read


def finished(folder: Path) -> bool:
    """Whether the reproduce job of ``folder`` finished training and its team-size evaluation."""
    status = read_status(folder)
    return bool(status.get("train_done") and status.get("team_sizes_done"))


def commit_of(copied: Path) -> str:
    """The package commit a copied run ran from (its ``committed.json``)."""
    record = copied / COMMITTED_FILE
    if not record.is_file():
        raise FileNotFoundError(f"{record} is missing: {copied} is not a complete copy of a run (copy it again)")
    return json.loads(record.read_text())["package_commit"]


def copy_run(folder: Path, target: Path, commit: str) -> Path:
    """Copies the finished run ``folder``'s result files into ``target`` (see the module)."""
    status = read_status(folder)
    if not status.get("train_done"):
        raise ValueError(f"{folder} has not finished training (its status.json says {status.get('state')!r}): "
                         "copy it once its job has finished")
    experiment = Path(status["experiment"])
    (target / ".hydra").mkdir(parents=True, exist_ok=True)
    (target / "experiment").mkdir(exist_ok=True)
    for name in HYDRA_FILES:
        shutil.copyfile(folder / ".hydra" / name, target / ".hydra" / name)
    for name in (*TEAM_SIZE_FILES, PLAN_FILE):
        if (folder / name).is_file():
            shutil.copyfile(folder / name, target / name)
    for path in experiment.glob("*.json"):
        shutil.copyfile(path, target / "experiment" / path.name)
    record = {"package_commit": commit, "solo_run": solo_run_record(experiment)}
    write_text_atomically(target / COMMITTED_FILE, json.dumps(record, indent=1))
    write_text_atomically(target / "status.json", json.dumps(status, indent=1))
    return target


def drop_checkpoints(folder: Path) -> int:
    """Deletes the finished run ``folder``'s checkpoints; returns the bytes freed."""
    if not finished(folder):
        raise ValueError(f"{folder} has not finished: its checkpoints are kept, a rerun resumes from them")
    freed = 0
    for path in (Path(read_status(folder)["experiment"]) / "checkpoints").glob("*.pt"):
        freed += path.stat().st_size
        path.unlink()
    return freed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    verbs = parser.add_subparsers(dest="verb", required=True)
    find = verbs.add_parser("find", help="print the run folder launched with these overrides")
    find.add_argument("runs", type=Path)
    find.add_argument("overrides", nargs="+")
    copy = verbs.add_parser("copy", help="copy a finished run's result files")
    copy.add_argument("folder", type=Path)
    copy.add_argument("target", type=Path)
    copy.add_argument("--commit", required=True, help="the package commit the run ran from")
    done = verbs.add_parser("finished", help="exit 0 if the run trained and evaluated its team sizes, else 1")
    done.add_argument("folder", type=Path)
    commit = verbs.add_parser("commit-of", help="print the package commit a copied run ran from")
    commit.add_argument("folder", type=Path)
    drop = verbs.add_parser("drop-checkpoints", help="delete a finished run's checkpoints")
    drop.add_argument("folder", type=Path)
    args = parser.parse_args()
    if args.verb == "drop-checkpoints":
        print(f"[lane] {drop_checkpoints(args.folder) / 2**30:.2f} GiB of checkpoints deleted: {args.folder}")
        return
    if args.verb == "commit-of":
        print(f"package {commit_of(args.folder)}")
        return
    if args.verb == "finished":
        raise SystemExit(0 if finished(args.folder) else 1)
    if args.verb == "find":
        folder = find_run(args.runs, args.overrides)
        if folder is None:
            raise SystemExit(f"no run under {args.runs} was launched with {' '.join(args.overrides)}")
        print(folder)
    else:
        print(copy_run(args.folder, args.target, args.commit))


if __name__ == "__main__":
    main()
