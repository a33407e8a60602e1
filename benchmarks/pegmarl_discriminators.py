"""How well PegMARL's discriminators tell agent from expert, batch by batch, read from
finished reproduce runs (BenchMARL's csv logs, ``train/agents/pegmarl/*``), grouped by
``pegmarl.discriminator_input`` and pooled over seeds.

    python benchmarks/pegmarl_discriminators.py <runs folder> [--out pegmarl_discriminators.csv]

An accuracy near 1 on agent samples from the first batch on means the discriminator
separates agent from expert by something the agent cannot change by acting like the
expert (with ``full`` inputs: the neighbours in N_i, which the counterpart's
demonstrations never show).
"""
from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path
from typing import Dict, List

from omegaconf import OmegaConf

from benchmarl_mates.reproduce.job import read_status

LOGGED = ("behaviour_agent_accuracy", "behaviour_expert_accuracy", "transition_agent_accuracy",
          "transition_expert_accuracy", "shaping")


def _logged(experiment: Path, name: str) -> List[float]:
    (path,) = experiment.rglob(f"scalars/train_agents_pegmarl_{name}.csv")
    with open(path) as f:
        return [float(row[1]) for row in csv.reader(f)]


def read(runs: Path) -> Dict[str, Dict[str, List[List[float]]]]:
    """``{discriminator input: {logged name: [per-seed list of per-batch values]}}``."""
    found: Dict[str, Dict[str, List[List[float]]]] = defaultdict(lambda: defaultdict(list))
    for overrides_file in sorted(runs.rglob(".hydra/overrides.yaml")):
        overrides = dict(o.lstrip("+").split("=", 1) for o in OmegaConf.load(overrides_file))
        if overrides.get("model") != "pegmarl":
            continue
        folder = overrides_file.parent.parent
        if not read_status(folder).get("train_done"):
            continue  # still training, or failed
        choice = overrides.get("pegmarl.discriminator_input", "full")
        for name in LOGGED:
            found[choice][name].append(_logged(folder, name))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--out", type=Path, default=Path("pegmarl_discriminators.csv"))
    args = parser.parse_args()
    found = read(args.runs)
    rows = []
    for choice, logged in sorted(found.items()):
        seeds = len(logged[LOGGED[0]])
        batches = min(len(v) for v in logged[LOGGED[0]])
        for batch in range(batches):
            means = {name: sum(v[batch] for v in logged[name]) / seeds for name in LOGGED}
            rows.append([choice, seeds, batch + 1, *(f"{means[n]:.3f}" for n in LOGGED)])
    with open(args.out, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["discriminator_input", "seeds", "batch", *LOGGED])
        writer.writerows(rows)
    print("| input | seeds | batch | " + " | ".join(LOGGED) + " |")
    print("|---" * (3 + len(LOGGED)) + "|")
    for row in rows:
        print("| " + " | ".join(str(x) for x in row) + " |")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
