"""Table I (parameters optimised during multi-agent training), IPPO columns, from the
networks really built. Writes reproduce/results/table1.md.

    python reproduce/table1.py

Solo phases are CI-sized here: the counts do not depend on the solo weights.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.compose import experiment_from_overrides

TASKS = {"Navigation IPPO": "vmas/navigation", "Discovery IPPO": "vmas/discovery_lidar"}
METHODS = {"Classic MARL": "layers/mlp", "MATES": "mates", "MATES-NH": "mates_nh"}
PAPER = {
    ("Classic MARL", "Navigation IPPO"): 142_602, ("Classic MARL", "Discovery IPPO"): 149_258,
    ("MATES", "Navigation IPPO"): 5_029, ("MATES", "Discovery IPPO"): 8_383,
    ("MATES-NH", "Navigation IPPO"): 4_772, ("MATES-NH", "Discovery IPPO"): 8_126,
}


def trainable(model: str, task: str, folder: str) -> int:
    experiment = experiment_from_overrides(
        ["algorithm=ippo", f"model={model}", f"task={task}", "experiment=ci",
         f"experiment.save_folder={folder}"]
    )
    return experiment_parameter_counts(experiment)["agents"].trainable


def main():
    folder = tempfile.mkdtemp(prefix="mates_table1_")
    counts = {(m, t): trainable(model, task, folder) for m, model in METHODS.items() for t, task in TASKS.items()}
    lines = ["| Method | " + " | ".join(TASKS) + " |", "|---|" + "---|" * len(TASKS)]
    for method in METHODS:
        cells = []
        for column in TASKS:
            ours, classic = counts[method, column], counts["Classic MARL", column]
            cells.append(f"{ours:,} ({100 * ours / classic:.1f}%), paper {PAPER[method, column]:,}")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    out = Path(__file__).parent / "results" / "table1.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text(table + "\n")
    print(table)
    print(f"written to {out}")


if __name__ == "__main__":
    main()
