"""Table I (parameters optimised during multi-agent training), all five columns, from the
networks really built, for the paper's three rows and every other model-level method
(trainable of total, as printed at set-up); then the same for the algorithms beyond the
paper's two (MAPPO, MASAC, MADDPG, IDDPG, IQL, VDN, QMIX), a second table beside Table I.
Writes reproduce/results/table1.md.

    python reproduce/table1.py

Solo phases are CI-sized here: the counts do not depend on the solo weights. The second
table's VMAS cells are built with the paper's training team of 8: a centralised critic's
(and QMIX's mixer's) input grows with the team.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.methods import CLASSIC_VMAS, METHODS as ALL_METHODS

#: column -> (algorithm, task, overrides); POGEMA built small: counts do not depend on it
TASKS = {
    "POGEMA": ("ippo", "pogema/lifelong", ["task.num_agents=4", "task.size=12"]),
    "Navigation IPPO": ("ippo", "vmas/navigation", []),
    "Discovery IPPO": ("ippo", "vmas/discovery_lidar", []),
    "Navigation ISAC": ("isac", "vmas/navigation", []),
    "Discovery ISAC": ("isac", "vmas/discovery_lidar", []),
}
TEAM_OF_8 = ["task.n_agents=8"]
DISCRETE = ["experiment.prefer_continuous_actions=false"]
#: the second table: every other BenchMARL algorithm with a decentralised actor
REACH = {
    "Navigation MAPPO": ("mappo", "vmas/navigation", TEAM_OF_8),
    "Navigation MASAC": ("masac", "vmas/navigation", TEAM_OF_8),
    "Navigation MADDPG": ("maddpg", "vmas/navigation", TEAM_OF_8),
    "Navigation IDDPG": ("iddpg", "vmas/navigation", TEAM_OF_8),
    "Navigation IQL (discrete)": ("iql", "vmas/navigation", [*TEAM_OF_8, *DISCRETE]),
    "Navigation VDN (discrete)": ("vdn", "vmas/navigation", [*TEAM_OF_8, *DISCRETE]),
    "Navigation QMIX (discrete)": ("qmix", "vmas/navigation", [*TEAM_OF_8, *DISCRETE]),
    "POGEMA IQL": ("iql", "pogema/lifelong", ["task.num_agents=4", "task.size=12"]),
}
#: Table I's rows, one per method of methods.py (POGEMA's Classic network is Classic MARL's row)
METHODS = {"Classic MARL": CLASSIC_VMAS, **{m.label: name for name, m in ALL_METHODS.items() if m.label != "Classic MARL"}}
PAPER = {
    "Classic MARL": [121_542, 142_602, 149_258, 214_538, 224_522],
    "MATES": [8_931, 5_029, 8_383, 8_189, 13_220],
    "MATES-NH": [1_186, 4_772, 8_126, 7_675, 12_706],
}


def counts(method: str, column: str, folder: str):
    """The method's counts in ``column`` (``None`` where it does not run under the algorithm)."""
    algorithm, task, extra = {**TASKS, **REACH}[column]
    model = METHODS[method]
    if task.startswith("pogema/") and model == "layers/mlp":
        model = "layers/pogema_resnet"
    if model in ALL_METHODS and algorithm not in ALL_METHODS[model].algorithms:
        return None
    experiment = experiment_from_overrides(
        [f"algorithm={algorithm}", f"model={model}", f"task={task}", "experiment=ci",
         f"experiment.save_folder={folder}", *extra]
    )
    return experiment_parameter_counts(experiment)["agents"]


def trainable_of_total(built, columns):
    """Every model-level method's trainable of total in ``columns``, as table rows."""
    rows = []
    for method in METHODS:
        cells = [f"{built[method, c].trainable:,} of {built[method, c].total:,}" if built[method, c] else "—" for c in columns]
        rows.append(f"| {method} | " + " | ".join(cells) + " |")
    return rows


def header(columns):
    return ["| Method | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]


def main():
    folder = tempfile.mkdtemp(prefix="mates_table1_")
    built = {(m, t): counts(m, t, folder) for m in METHODS for t in [*TASKS, *REACH]}
    lines = header(TASKS)
    for method in PAPER:
        cells = []
        for column, paper in zip(TASKS, PAPER[method]):
            ours, classic = built[method, column].trainable, built["Classic MARL", column].trainable
            cells.append(f"{ours:,} ({100 * ours / classic:.1f}%), paper {paper:,}")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    lines += ["", "Trainable of total, every model-level method:", "", *header(TASKS), *trainable_of_total(built, TASKS)]
    lines += ["", "Beyond the paper: every other BenchMARL algorithm with a decentralised actor (trainable, % of "
              "Classic MARL's where BenchMARL has a Classic network for the cell; — where the method has no "
              "meaning under the algorithm):", "", *header(REACH)]
    for method in PAPER:
        cells = []
        for column in REACH:
            ours, classic = built[method, column], built["Classic MARL", column]
            share = f" ({100 * ours.trainable / classic.trainable:.1f}%)" if ours and classic else ""
            cells.append(f"{ours.trainable:,}{share}" if ours else "—")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    lines += ["", "Trainable of total, every model-level method:", "", *header(REACH), *trainable_of_total(built, REACH)]
    table = "\n".join(lines)
    out = Path(__file__).parent / "results" / "table1.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text(table + "\n")
    print(table)
    print(f"written to {out}")


if __name__ == "__main__":
    main()
