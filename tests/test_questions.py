"""The research questions across cells (benchmarl_mates.reproduce.questions): MATES'
advantage per team size in percent of Solo, its sign by the metric's direction, the
difference of differences when the sides have solo phases of their own, the files."""
import csv
import math

import pytest

from benchmarl_mates.intervals import mean_ci95
from benchmarl_mates.reproduce.questions import Comparison, Side, differences, write


def raw(folder, rows):
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "raw.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["cell", "method", "seed", "n_agents", "metric", "value"])
        for method, metric, size, values in rows:
            for i, value in enumerate(values):
                writer.writerow(["IPPO vmas/navigation", method, i % 3, size, metric, value])
    return folder


def test_advantage_is_signed_by_the_metric_and_scaled_by_solo(tmp_path):
    folder = raw(tmp_path / "a", [
        ("MATES", "steps_to_complete", 8, [50.0, 52.0, 54.0]), ("Classic MARL", "steps_to_complete", 8, [70.0, 75.0, 80.0]),
        ("Solo", "steps_to_complete", 8, [40.0, 40.0, 40.0]), ("MATES", "steps_to_complete", 16, [90.0, 90.0, 90.0]),
        ("MATES", "targets_covered", 8, [6.0, 7.0]), ("Classic MARL", "targets_covered", 8, [3.0, 4.0]),
        ("Solo", "targets_covered", 8, [5.0, 5.0]),
    ])
    side = lambda method: Side(folder, "IPPO vmas/navigation", method)  # noqa: E731
    # fewer steps is better: MATES 52 against Classic's 75 is +23 steps, 57.5% of Solo's 40
    [row] = differences(Comparison("RQ1", "Nav", "steps_to_complete", side("MATES"), side("Classic MARL"), side("Solo")))
    assert row["n_agents"] == 8  # 16 has no Classic or Solo episodes: left out
    assert row["advantage"] == pytest.approx(23.0) and row["advantage_pct"] == pytest.approx(57.5)
    half = math.hypot(mean_ci95([50.0, 52.0, 54.0])[1], mean_ci95([70.0, 75.0, 80.0])[1])
    assert row["ci95"] == pytest.approx(half) and row["ci95_pct"] == pytest.approx(100 * half / 40)
    # more targets is better: 6.5 against 3.5 is +3
    [row] = differences(Comparison("RQ1", "Nav", "targets_covered", side("MATES"), side("Classic MARL"), side("Solo")))
    assert row["advantage"] == pytest.approx(3.0) and row["advantage_pct"] == pytest.approx(60.0)


def test_sides_of_other_solo_phases_are_read_against_their_own_solo(tmp_path):
    first = raw(tmp_path / "first", [("MATES", "throughput", 8, [0.5, 0.5]), ("Solo", "throughput", 8, [0.4, 0.4])])
    second = raw(tmp_path / "second", [("MATES-NH", "throughput", 8, [0.7, 0.7]), ("Solo", "throughput", 8, [0.8, 0.8])])
    cell = "IPPO vmas/navigation"
    comparison = Comparison("RQ4", "Nav", "throughput", Side(first, cell, "MATES"), Side(second, cell, "MATES-NH"),
                            Side(first, cell, "Solo"), references=(Side(first, cell, "Solo"), Side(second, cell, "Solo")))
    [row] = differences(comparison)
    # MATES is 0.1 above its Solo, MATES-NH 0.1 below its own: +0.2, though 0.5 < 0.7
    assert row["advantage"] == pytest.approx(0.2) and row["advantage_pct"] == pytest.approx(50.0)


def test_write_makes_the_csv_and_png_and_a_missing_method_is_named(tmp_path):
    folder = raw(tmp_path / "a", [("MATES", "throughput", s, [1.0, 2.0]) for s in (2, 4)]
                 + [("Solo", "throughput", s, [1.0, 1.0]) for s in (2, 4)])
    cell = "IPPO vmas/navigation"
    good = Comparison("RQ2", "Nav", "throughput", Side(folder, cell, "MATES"), Side(folder, cell, "Solo"), Side(folder, cell, "Solo"))
    rows = write([good], {"RQ2": "RQ2: MATES vs Solo"}, tmp_path / "out")
    assert [r["n_agents"] for r in rows] == [2, 4]
    assert (tmp_path / "out" / "questions.png").stat().st_size > 0
    with open(tmp_path / "out" / "questions.csv") as f:
        assert len(list(csv.DictReader(f))) == 2
    bad = Comparison("RQ1", "Nav", "throughput", Side(folder, cell, "MATES"), Side(folder, cell, "Classic MARL"), Side(folder, cell, "Solo"))
    with pytest.raises(ValueError, match="no 'throughput' episodes of method 'Classic MARL'"):
        differences(bad)
    with pytest.raises(FileNotFoundError, match="aggregate the figure first"):
        differences(Comparison("RQ1", "Nav", "throughput", Side(tmp_path / "none", cell, "MATES"),
                               Side(folder, cell, "Solo"), Side(folder, cell, "Solo")))
