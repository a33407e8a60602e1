"""Which runs of a reproduce sweep are done, running, failed or pending, with wall times.

    python -m benchmarl_mates.reproduce.progress <runs folder> [--sweeps <multirun.yaml> ...]
        [--watch 60] [--check]

The runs folder is a sweep's ``hydra.sweep.dir`` (``<reproduce.out>/runs/<scale>``). The
expected runs are those of the given sweeps' ``multirun.yaml`` files (default: the last
sweep launched there), each in the folder Hydra names by its overrides; a run's state is
its ``status.json``. ``--check`` exits 1 if a run failed or none was found.
"""
from __future__ import annotations

import argparse
import itertools
import time
from pathlib import Path
from typing import Dict, List, Tuple

from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from benchmarl_mates.reproduce.job import read_status, StatusError


def expected_runs(sweep_dir: Path, multirun: Path) -> List[Path]:
    """The run folders of the sweep recorded in ``multirun`` (a ``multirun.yaml``), as
    Hydra's ``override_dirname`` names them (sorted ``key=value`` lines, excluded keys left out)."""
    recorded = OmegaConf.load(multirun)
    naming = recorded.hydra.job.config.override_dirname
    choices: List[List[Tuple[str, str]]] = []
    for override in OverridesParser.create().parse_overrides(list(recorded.hydra.overrides.task)):
        if override.key_or_group in naming.exclude_keys:
            continue
        key = override.get_key_element()
        values = override.sweep_string_iterator() if override.is_sweep_override() else [override.get_value_element_as_str()]
        choices.append([(key, value) for value in values])
    folders = []
    for combination in itertools.product(*choices):
        lines = sorted(f"{key}={value}" for key, value in combination)
        folders.append(sweep_dir / naming.item_sep.join(lines).replace("=", naming.kv_sep))
    return folders


def progress(sweep_dir: Path, sweeps: List[Path]) -> Dict[str, List[Tuple[Path, str, float]]]:
    """``{state: [(run folder, state detail, wall seconds so far)]}`` over the expected runs;
    state one of done, running, failed, pending."""
    table: Dict[str, List[Tuple[Path, str, float]]] = {"done": [], "running": [], "failed": [], "pending": []}
    folders = [f for sweep in sweeps if sweep.is_file() for f in expected_runs(sweep_dir, sweep)]
    for folder in dict.fromkeys(folders):
        try:
            status = read_status(folder)
        except StatusError as error:  # a record that cannot be read counts as a failure, named
            table["failed"].append((folder, str(error), 0.0))
            continue
        state = status.get("state", "pending")
        wall = sum(v for k, v in status.items() if k.endswith("_wall_s"))
        if state.startswith("running"):
            wall += time.time() - status.get("started", time.time())
        group = "running" if state.startswith("running") else state
        detail = status.get("error") or state
        table.setdefault(group, []).append((folder, detail, wall))
    return table


def report(sweep_dir: Path, sweeps: List[Path]) -> Dict[str, List]:
    table = progress(sweep_dir, sweeps)
    total = sum(len(rows) for rows in table.values())
    print(f"{sweep_dir}: " + ", ".join(f"{len(rows)} {state}" for state, rows in table.items()) + f" of {total}")
    for state, rows in table.items():
        for folder, detail, wall in rows:
            print(f"  {state:8s} {wall:7.0f} s  {folder.relative_to(sweep_dir)}"
                  + (f"  ({detail})" if state in ("failed", "running") else ""))
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--sweeps", type=Path, nargs="+", help="multirun.yaml files (default: <runs>/multirun.yaml)")
    parser.add_argument("--watch", type=float, help="report every this many seconds until none is pending or running")
    parser.add_argument("--check", action="store_true", help="exit 1 if a run failed or none was found")
    args = parser.parse_args()
    sweeps = args.sweeps or [args.runs / "multirun.yaml"]
    while True:
        table = report(args.runs, sweeps)
        if not args.watch or not (table["pending"] or table["running"]):
            break
        time.sleep(args.watch)
    if args.check and (table["failed"] or not table["done"]):
        raise SystemExit(1)


if __name__ == "__main__":
    main()
