"""Do two versions of the package train the same weights? Digests of the checkpoints of a
fixed set of CI-sized runs, written by one install and compared with another's.

    python benchmarks/bit_identical.py run --out before.json     # with the old install
    python benchmarks/bit_identical.py run --out after.json      # with the new one
    python benchmarks/bit_identical.py compare before.json after.json

The runs: MATES under each of BenchMARL's nine algorithms, every method under IPPO (Classic
MARL, PegMARL and R2BC included) and those that start from solo weights under ISAC, on VMAS
Navigation at ``experiment=ci``, seed 0, one thread, each with a private solo cache
(so that its solo phase trains too). Each run's record: the sha256 of every tensor of its
final checkpoint's losses and of its solo phase's checkpoint. ``compare`` prints one line per
run (identical, or the tensors that differ) and exits 1 if any differs. A refactor that must
not change what trains passes it; one that fixes what trains names the runs it changes.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

ALGORITHMS = ["ippo", "mappo", "isac", "masac", "iddpg", "maddpg", "iql", "vdn", "qmix"]
IPPO_METHODS = ["mates", "mates_nh", "solo", "solo_visible", "finetune", "adapter_only", "random", "frozen_random",
                "classic", "pegmarl", "r2bc"]
#: ISAC's, beside MATES: the methods whose solo weights fill SAC's re-sampled Q-slots
ISAC_METHODS = ["mates_nh", "solo", "finetune", "frozen_random"]
DISCRETE = {"iql", "vdn", "qmix"}


def runs():
    """``{name: overrides}`` of the compared runs."""
    chosen = {f"{a}/mates": [f"algorithm={a}", "model=mates"] for a in ALGORITHMS}
    chosen.update({f"ippo/{m}": ["algorithm=ippo", f"model={m}"] for m in IPPO_METHODS})
    chosen.update({f"isac/{m}": ["algorithm=isac", f"model={m}"] for m in ISAC_METHODS})
    chosen["ippo/classic"] = ["algorithm=ippo", "model=layers/mlp"]
    for name, overrides in chosen.items():
        if name.split("/")[0] in DISCRETE:
            overrides.append("experiment.prefer_continuous_actions=false")
    return chosen


def tensor_digests(path: Path) -> dict:
    """``{key: sha256}`` of every tensor under the checkpoint's ``loss_*`` entries."""
    import torch

    state = torch.load(path, map_location="cpu", weights_only=True)
    digests = {}
    for entry, values in sorted(state.items()):
        if not (isinstance(entry, str) and entry.startswith("loss_")):
            continue
        for key, value in sorted(values.items()):
            if isinstance(value, torch.Tensor):
                digests[f"{entry}/{key}"] = hashlib.sha256(value.detach().contiguous().numpy().tobytes()).hexdigest()
    return digests


def run(out: Path, only) -> None:
    import torch
    from tqdm import tqdm

    from benchmarl_mates.compose import experiment_from_overrides

    torch.set_num_threads(1)
    records = {}
    chosen = {k: v for k, v in runs().items() if not only or k in only}
    for name, overrides in tqdm(chosen.items(), desc="runs"):
        with tempfile.TemporaryDirectory() as folder:
            os.environ["BENCHMARL_MATES_CACHE"] = str(Path(folder) / "cache")
            experiment = experiment_from_overrides(
                [*overrides, "task=vmas/navigation", "experiment=ci", "seed=0", f"experiment.save_folder={folder}"])
            experiment.run()
            (final,) = Path(folder).glob("*/checkpoints/checkpoint_1200.pt")
            solo = sorted((Path(folder) / "cache").rglob("checkpoint_*.pt"))
            records[name] = {"run": tensor_digests(final), "solo": [tensor_digests(p) for p in solo]}
    out.write_text(json.dumps(records, indent=1, sort_keys=True))
    print(f"{len(records)} runs -> {out}")


def compare(before: Path, after: Path) -> int:
    old, new = json.loads(before.read_text()), json.loads(after.read_text())
    different = 0
    for name in sorted(set(old) | set(new)):
        if name not in old or name not in new:
            print(f"{name}: only in {before if name in old else after}")
            different += 1
            continue
        changed = []
        for part in ("solo", "run"):
            a, b = old[name][part], new[name][part]
            if part == "solo":
                a = {f"{i}/{k}": v for i, d in enumerate(a) for k, v in d.items()}
                b = {f"{i}/{k}": v for i, d in enumerate(b) for k, v in d.items()}
            changed += [f"{part}:{k}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
        print(f"{name}: " + ("identical" if not changed else f"{len(changed)} tensors differ: {changed[:6]}"))
        different += bool(changed)
    print(f"{len(set(old) | set(new)) - different} of {len(set(old) | set(new))} runs identical")
    return 1 if different else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    verbs = parser.add_subparsers(dest="verb", required=True)
    go = verbs.add_parser("run", help="train the runs and write their digests")
    go.add_argument("--out", type=Path, required=True)
    go.add_argument("--only", nargs="*", default=[], help="run names (e.g. isac/mates); default: all")
    both = verbs.add_parser("compare", help="compare two digest files")
    both.add_argument("before", type=Path)
    both.add_argument("after", type=Path)
    args = parser.parse_args(argv)
    if args.verb == "run":
        run(args.out, args.only)
        return 0
    return compare(args.before, args.after)


if __name__ == "__main__":
    sys.exit(main())
