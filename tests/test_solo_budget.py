"""The solo budget of a cell, chosen by measurement (``reproduce/solo_budget.py``), on
hand-made run records: the criterion, the order budgets are tried in, the lane's plan."""
import json

import pytest

from benchmarl_mates.reproduce.solo_budget import BUDGET_KEY, RANDOM_RUN, main, plan, solo_run, verdicts

BASE = ["scale=long", "reproduce.figure=fig3", "algorithm=isac", "task=vmas/discovery_lidar", "task.n_agents=8"]


def _run(runs, overrides, points, kept=None):
    """A finished run's record (as the lane copies it) with ``points``: {size: (mean, ci95)}."""
    folder = runs / str(len(list(runs.iterdir())) if runs.exists() else 0)
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in [*BASE, *overrides]))
    (folder / "status.json").write_text(json.dumps({"train_done": True, "team_sizes_done": True, "trained": True,
                                                    "experiment": str(folder / "experiment")}))
    metrics = {str(s): {"targets_covered": {"mean": m, "ci95": c, "n": 30}} for s, (m, c) in points.items()}
    (folder / "team_sizes.json").write_text(json.dumps({"metrics": metrics}))
    selected = None if kept is None else {"frames": kept, "headline_value": 1.7}
    (folder / "committed.json").write_text(json.dumps({"package_commit": "abc", "solo_run": {"selected": selected}}))
    return folder


RANDOM = {1: (0.67, 0.32), 8: (4.40, 0.82), 16: (11.8, 1.7)}


def test_budgets_are_tried_in_order_and_the_first_competent_one_is_chosen(tmp_path):
    runs = tmp_path / "runs"
    # nothing yet: the Random run and the smallest budget are what the lane needs
    random, judged, pending = verdicts(runs, BASE, [480_000, 240_000], 8, 2.0)
    assert random is None and judged == [] and pending == [240_000, 480_000]
    lines = plan(BASE, random, judged, pending, ["mates"], [0])
    assert lines == [" ".join([*BASE, *RANDOM_RUN]), " ".join([*BASE, *solo_run(240_000)])]

    _run(runs, RANDOM_RUN, RANDOM)
    # twice Random alone, but its interval at 8 agents touches Random's: not competent
    _run(runs, solo_run(240_000), {1: (1.5, 0.3), 8: (6.0, 0.8), 16: (10.0, 1.8)}, kept=84_000)
    random, judged, pending = verdicts(runs, BASE, [240_000, 480_000, 960_000], 8, 2.0)
    (first,) = judged
    assert first.ratio_alone == pytest.approx(1.5 / 0.67) and not first.apart_in_team and not first.competent
    assert first.kept == (84_000, 1.7) and pending == [480_000, 960_000]

    _run(runs, solo_run(480_000), {1: (1.4, 0.3), 8: (6.5, 0.8), 16: (12.0, 1.8)})
    random, judged, pending = verdicts(runs, BASE, [240_000, 480_000, 960_000], 8, 2.0)
    assert [v.competent for v in judged] == [False, True] and pending == []  # 960k is never trained
    lines = plan(BASE, random, judged, pending, ["mates", "layers/mlp"], [0, 1])
    assert lines[-4:] == [" ".join([*BASE, "solo.select=best_headline", f"{BUDGET_KEY}=480000", f"model={m}",
                                    f"seed={s}"]) for m in ("mates", "layers/mlp") for s in (0, 1)]


def test_with_no_competent_budget_the_closest_is_run_and_the_table_says_so(tmp_path, monkeypatch, capsys):
    runs = tmp_path / "runs"
    _run(runs, RANDOM_RUN, RANDOM)
    for budget in (240_000, 480_000):  # the same early checkpoint kept at both budgets
        _run(runs, solo_run(budget), {1: (0.73, 0.31), 8: (6.17, 1.01), 16: (10.17, 1.83)}, kept=84_000)
    monkeypatch.setattr("sys.argv", ["solo_budget", str(runs), "--base", " ".join(BASE), "--budgets", "240000",
                                     "480000", "--write", str(tmp_path / "table"), "--plan", "--then", "mates",
                                     "--seeds", "0"])
    main()
    assert capsys.readouterr().out.splitlines()[-1].endswith(f"{BUDGET_KEY}=240000 model=mates seed=0")
    table = (tmp_path / "table" / "solo_budget.md").read_text()
    assert "| Solo, 480,000 frames | 84,000 frames (1.70) | 0.73 ± 0.31 | 6.17 ± 1.01 | 10.17 ± 1.83 | 1.09 | no |" \
           " not competent |" in table
    assert "No budget tried is competent; the cell runs at the closest, **240,000 frames**" in table
    assert (tmp_path / "table" / "solo_budget.csv").read_text().startswith("policy,checkpoint kept")


def test_a_run_without_the_sizes_the_criterion_reads_names_the_setting(tmp_path):
    runs = tmp_path / "runs"
    _run(runs, RANDOM_RUN, {2: (1.0, 0.3), 8: (4.4, 0.8)})
    _run(runs, solo_run(240_000), {2: (1.0, 0.3), 8: (6.0, 0.8)})
    with pytest.raises(ValueError, match=r"no evaluation at 1 agent\(s\): evaluate both with reproduce.team_sizes"):
        verdicts(runs, BASE, [240_000], 8, 2.0)


def test_the_reports_solo_budget_table_is_the_one_the_lane_committed():
    from pathlib import Path

    root = Path(__file__).parents[1] / "reproduce"
    table = (root / "measured" / "long_isac_discovery" / "solo_budget.md").read_text().strip().splitlines()
    report = (root / "RESULTS.md").read_text().splitlines()
    start = report.index(table[0])
    assert report[start:start + len(table)] == table, "copy measured/long_isac_discovery/solo_budget.md into RESULTS.md"
