"""The paper's four research questions across the five cells, from the figure folders in
reproduce/measured/ (each cell at the largest budget measured for it): MATES against
Classic MARL (RQ1), Solo (RQ2), Adapter-only (RQ3) and MATES-NH (RQ4) at each team size.
Writes reproduce/measured/questions/{questions.csv,questions.png}.

    python reproduce/questions.py [--out DIR]

How the advantage and its interval are computed: benchmarl_mates/reproduce/questions.py.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from benchmarl_mates.reproduce.questions import Comparison, Side, write

MEASURED = Path(__file__).resolve().parent / "measured"
QUESTIONS = {
    "RQ1": "RQ1: MATES vs Classic MARL",
    "RQ2": "RQ2: MATES vs Solo",
    "RQ3": "RQ3: MATES vs Adapter-only",
    "RQ4": "RQ4: MATES vs MATES-NH",
}


def side(folder: str, cell: str, method: str) -> Side:
    return Side(MEASURED / folder, cell, method)


def comparisons():
    nav, nav600k = "IPPO vmas/navigation", "IPPO vmas/navigation, 600,000 frames"
    mates600k = side("nav600k_fig3", nav, "MATES (experiment.max_n_frames=600000, experiment.evaluation_interval=60000)")
    solo600k = side("nav600k_fig3", nav, "Solo (experiment.max_n_frames=600000, experiment.evaluation_interval=60000)")
    label = "IPPO Navigation, 600k (RQ3: 60k, seed 0)"
    yield Comparison("RQ1", label, "steps_to_complete", mates600k, side("nav600k_classic_fig3", nav600k, "Classic MARL"),
                     solo600k)
    yield Comparison("RQ2", label, "steps_to_complete", mates600k, solo600k, solo600k)
    yield Comparison("RQ3", label, "steps_to_complete", side("fig4_mini_team8", nav, "MATES (identity)"),
                     side("fig4_mini_team8", nav, "Adapter-only"), side("fig4_mini_team8", nav, "Solo"))
    # MATES-NH's 600k runs had solo phases of their own: each side against its own Solo
    yield Comparison("RQ4", label, "steps_to_complete", mates600k, side("nav600k_more_fig3", nav600k, "MATES-NH"), solo600k,
                     references=(solo600k, side("nav600k_more_fig3", nav600k, "Solo")))
    # each cell: its name in the figure folders, its label, metric, Fig. 3 and Fig. 4 folders, and the questions a
    # longer budget answers at 3 seeds: question -> (that folder, the cell's name there); the others read the mini
    # folders. A method's name there is the method's alone: the aggregate names a method by the settings it read
    # that its runs do not share (the solo budget ISAC Discovery's runs share, solo_budget.md, names none)
    discovery600k = ("long_ippo_discovery", "IPPO vmas/discovery_lidar, 600,000 frames")
    isac600k = ("long_isac_navigation", "ISAC vmas/navigation, 600,000 frames")
    pogema30k = ("long_ippo_pogema", "IPPO pogema/lifelong, 30,000 frames")
    pogema30k_ablations = ("long_ippo_pogema/fig4", pogema30k[1])
    isac_discovery600k = ("long_isac_discovery", "ISAC vmas/discovery_lidar, 600,000 frames")
    isac_discovery600k_ablations = ("long_isac_discovery/fig4", isac_discovery600k[1])
    cells = [
        ("IPPO vmas/discovery_lidar", "IPPO Discovery, 600k (RQ3, RQ4: 60k)", "targets_covered", "discovery_ippo_fig3",
         "discovery_ippo_fig4", {"RQ1": discovery600k, "RQ2": discovery600k}),
        ("IPPO pogema/lifelong", "IPPO POGEMA, 30k (4 agents, 12x12)", "throughput", "pogema_ippo_fig3", "pogema_ippo_fig4",
         {"RQ1": pogema30k, "RQ2": pogema30k, "RQ3": pogema30k_ablations, "RQ4": pogema30k}),
        ("ISAC vmas/navigation", "ISAC Navigation, 600k (RQ3, RQ4: 60k)", "steps_to_complete", "isac_fig3", "isac_fig4",
         {"RQ1": isac600k, "RQ2": isac600k}),
        ("ISAC vmas/discovery_lidar", "ISAC Discovery, 600k", "targets_covered", "isac_fig3", "isac_fig4",
         {"RQ1": isac_discovery600k, "RQ2": isac_discovery600k, "RQ3": isac_discovery600k_ablations,
          "RQ4": isac_discovery600k}),
    ]
    for cell, label, metric, baselines, ablations, longer in cells:
        def sides(question, folder, *methods):
            folder, name = longer.get(question, (folder, cell))
            return [side(folder, name, method) for method in methods]

        mates, classic, solo = sides("RQ1", baselines, "MATES", "Classic MARL", "Solo")
        yield Comparison("RQ1", label, metric, mates, classic, solo)
        mates, solo = sides("RQ2", baselines, "MATES", "Solo")
        yield Comparison("RQ2", label, metric, mates, solo, solo)
        mates, adapter_only, solo = sides("RQ3", ablations, "MATES", "Adapter-only", "Solo")
        yield Comparison("RQ3", label, metric, mates, adapter_only, solo)
        mates, mates_nh, solo = sides("RQ4", baselines, "MATES", "MATES-NH", "Solo")
        yield Comparison("RQ4", label, metric, mates, mates_nh, solo)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=MEASURED / "questions", help="folder of questions.csv and .png")
    out = parser.parse_args().out
    rows = write(list(comparisons()), QUESTIONS, out)
    print(f"{len(rows)} points -> {out}/questions.csv, {out}/questions.png")
