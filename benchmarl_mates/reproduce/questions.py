"""The paper's research questions across the cells, from aggregated figure folders: for each
question one comparison per cell (MATES against the method the question names), at every
team size, as MATES' advantage in percent of the frozen Solo policy's score there (one
scale for every question: the competence MATES starts from).

    python reproduce/questions.py            # the measured folders, into reproduce/measured/questions/

A :class:`Comparison` names where both sides' held-out episodes are (a figure folder's
``raw.csv``: cell, method, seed, n_agents, metric, value). Its difference at a team size is
``mean(MATES) - mean(other)``; where the two sides come from different solo phases each is
read against the Solo of its own (``reference``): ``(MATES - its Solo) - (other - its Solo)``.
Sign: positive is MATES better (a metric where lower is better, as Navigation's steps, is
negated). Interval: the 95% Student-t half-widths of the pooled-episode means
(``intervals.mean_ci95``, as every table here) added in quadrature, so like them it covers
episodes, not a fourth seed. Percent: of the ``solo`` side's mean at that size (its
interval not counted).
Writes ``questions.csv`` and ``questions.png`` (one panel per question, one line per cell).
"""
from __future__ import annotations

import csv
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from benchmarl_mates.intervals import mean_ci95
from benchmarl_mates.tasks.registry import PROFILES

#: where lower is better in the shipped tasks' profiles (TaskProfile.lower_is_better); every
#: other metric is higher-is-better
LOWER_IS_BETTER = tuple(sorted({name for profile in PROFILES.values() for name in profile.lower_is_better}))


@dataclass(frozen=True)
class Side:
    """One method's episodes: ``folder/raw.csv`` rows of ``cell`` and ``method``."""

    folder: Path
    cell: str
    method: str


@dataclass(frozen=True)
class Comparison:
    """MATES against ``other`` for one question in one cell; ``label`` names the cell and
    its budget in the figure; ``solo``: the Solo the percent is of (MATES' solo phases).
    ``references``: each side's own Solo, when the sides' solo phases differ."""

    question: str
    label: str
    metric: str
    mates: Side
    other: Side
    solo: Side
    references: Optional[Tuple[Side, Side]] = None


def episodes(side: Side, metric: str) -> Tuple[Dict[int, List[float]], int]:
    """Team size -> the held-out episodes' values of ``metric`` (every seed pooled), and
    how many seeds they come from."""
    path = side.folder / "raw.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no raw.csv there; aggregate the figure first "
                                "(python -m benchmarl_mates.reproduce.aggregate)")
    by_size: Dict[int, List[float]] = defaultdict(list)
    seeds = set()
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if (row["cell"], row["method"], row["metric"]) == (side.cell, side.method, metric):
                by_size[int(row["n_agents"])].append(float(row["value"]))
                seeds.add(row["seed"])
    if not by_size:
        raise ValueError(f"{path} has no {metric!r} episodes of method {side.method!r} in cell {side.cell!r}")
    return dict(by_size), len(seeds)


def differences(comparison: Comparison) -> List[dict]:
    """One row per team size both sides have: the means, MATES' advantage and its interval."""
    sign = -1.0 if comparison.metric in LOWER_IS_BETTER else 1.0
    sides = [(comparison.mates, 1.0), (comparison.other, -1.0)]
    if comparison.references:
        sides += [(comparison.references[0], -1.0), (comparison.references[1], 1.0)]
    read = [episodes(side, comparison.metric) for side, _ in sides]
    data = [(values, weight) for (values, _), (_, weight) in zip(read, sides)]
    solo, _ = episodes(comparison.solo, comparison.metric)
    rows = []
    for size in sorted(set(solo).intersection(*(set(values) for values, _ in data))):
        summaries = [mean_ci95(values[size]) for values, _ in data]
        difference = sign * sum(weight * mean for (mean, _), (_, weight) in zip(summaries, data))
        half_width = math.sqrt(sum(ci ** 2 for _, ci in summaries))
        solo_mean = abs(mean_ci95(solo[size])[0])
        rows.append({
            "question": comparison.question, "cell": comparison.label, "metric": comparison.metric,
            "n_agents": size, "mates": summaries[0][0], "other": summaries[1][0], "solo": solo_mean,
            "advantage": difference, "ci95": half_width,
            "advantage_pct": 100 * difference / solo_mean if solo_mean else math.nan,
            "ci95_pct": 100 * half_width / solo_mean if solo_mean else math.nan,
            "seeds": min(read[0][1], read[1][1]),
        })
    return rows


def plot(rows: Sequence[dict], questions: Dict[str, str], out: Path) -> None:
    """One panel per question (its title from ``questions``), one line per cell with its band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = sorted({row["cell"] for row in rows})
    colour = {cell: plt.get_cmap("tab10")(i % 10) for i, cell in enumerate(cells)}
    columns = min(2, len(questions))
    rows_of_panels = math.ceil(len(questions) / columns)
    figure, axes = plt.subplots(rows_of_panels, columns, figsize=(6 * columns, 3.8 * rows_of_panels + 1.2), squeeze=False)
    for axis in axes.flat[len(questions):]:
        axis.set_visible(False)
    for axis, (question, title) in zip(axes.flat, questions.items()):
        for cell in cells:
            points = [r for r in rows if r["question"] == question and r["cell"] == cell]
            if not points:
                continue
            xs = [r["n_agents"] for r in points]
            ys = [r["advantage_pct"] for r in points]
            ci = [r["ci95_pct"] for r in points]
            axis.plot(xs, ys, marker="o", markersize=3, color=colour[cell], label=cell)
            axis.fill_between(xs, [y - c for y, c in zip(ys, ci)], [y + c for y, c in zip(ys, ci)],
                              color=colour[cell], alpha=0.15)
        axis.axhline(0, color="black", linewidth=0.8)
        axis.set_title(title, fontsize=10)
        axis.set_xlabel("agents at evaluation")
        axis.set_ylabel("MATES better (+) / worse (-), % of Solo")
    entries = {}
    for axis in axes.flat:
        for handle, label in zip(*axis.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    figure.tight_layout(rect=(0, 1.0 / figure.get_figheight(), 1, 1))
    figure.legend(list(entries.values()), list(entries), loc="lower center", ncol=3, fontsize=8, frameon=False)
    figure.savefig(out, dpi=110)
    plt.close(figure)


def write(comparisons: Sequence[Comparison], questions: Dict[str, str], out: Path) -> List[dict]:
    """``questions.csv`` and ``questions.png`` in ``out`` (made if missing); returns the rows."""
    out.mkdir(parents=True, exist_ok=True)
    rows = [row for comparison in comparisons for row in differences(comparison)]
    with open(out / "questions.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    plot(rows, questions, out / "questions.png")
    return rows
