"""The reproduce job as a Hydra multirun: run folders, status, skipping, failures, progress."""
import csv
import json
import re
import os
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarl_mates.reproduce.aggregate import aggregate
from benchmarl_mates.reproduce.progress import progress


def _sweep(tmp_path, *overrides):
    return subprocess.run(
        [sys.executable, "-m", "benchmarl_mates.reproduce.job", "-m", "scale=ci", "algorithm=ippo",
         "task=vmas/navigation", f"reproduce.out={tmp_path / 'out'}", *overrides],
        cwd=tmp_path, capture_output=True, text=True, timeout=900, env=dict(os.environ),
    )


def test_a_sweep_trains_records_skips_and_goes_on_after_a_failure(tmp_path):
    runs = tmp_path / "out" / "runs" / "ci"
    # through the scripts' default launcher, two worker processes: what a job holds must pickle
    # (python -m runs the job module as __main__, whose classes cannot be pickled)
    first = _sweep(tmp_path, "model=solo,layers/mlp", "reproduce.figure=fig3", "seed=0",
                   "hydra/launcher=joblib", "hydra.launcher.n_jobs=2")
    assert first.returncode == 0, first.stderr[-3000:]
    assert "PicklingError" not in first.stdout and "FAILED" not in first.stdout, first.stdout[-3000:]
    table = progress(runs, [runs / "multirun.yaml"])
    assert [len(table[s]) for s in ("done", "running", "failed", "pending")] == [2, 0, 0, 0]
    classic = runs / "algorithm=ippo,model=layers/mlp,seed=0,task=vmas/navigation"
    status = json.loads((classic / "status.json").read_text())
    assert status["train_done"] and status["team_sizes_done"] and status["trained"]
    assert status["train_wall_s"] > 0 and 0 < status["train_cpu_s"] < 4 * status["train_wall_s"]
    (machine,) = status["train_machines"]  # one attempt, at reproduce.threads (1)
    assert machine["torch_threads"] == 1 and machine["cores"] == os.cpu_count() and machine["cpu"]
    assert len(status["team_sizes_machines"]) == 1
    results = json.loads((classic / "team_sizes.json").read_text())
    assert sorted(results["metrics"]) == ["2", "4"]  # the ci scale's team sizes
    assert not json.loads((runs / "algorithm=ippo,model=solo,seed=0,task=vmas/navigation" / "status.json").read_text())["trained"]

    again = _sweep(tmp_path, "model=solo,layers/mlp", "reproduce.figure=fig3", "seed=0")
    assert again.stdout.count("train done before, skipped") == 2

    broken = _sweep(tmp_path, "model=mates,layers/mlp", "reproduce.figure=fig2", "seed=1",
                    f"++solo.checkpoint={tmp_path / 'missing.pt'}")
    assert broken.returncode == 0  # the sweep went on
    table = progress(runs, [runs / "multirun.yaml"])
    (failed,) = table["failed"]
    assert "mates" in str(failed[0]) and "Checkpoint not found" in failed[1]
    assert len(table["done"]) == 1


def test_aggregate_pools_seeds_into_the_table_and_figure(tmp_path):
    runs = tmp_path / "out" / "runs" / "ci"
    result = _sweep(tmp_path, "model=layers/mlp,random", "reproduce.figure=fig4", "seed=0,1")
    assert result.returncode == 0, result.stderr[-3000:]
    table = aggregate("fig4", runs, tmp_path / "fig4").read_text()
    # Classic MARL is not an ablation: the two Random policy runs; 2 seeds x 2 episodes pooled
    assert "2 runs, seeds [0, 1]" in table
    assert re.search(r"\| IPPO vmas/navigation \| Random policy \| steps_to_complete \| 4 \| [\d.]+ \| [\d.]+ \| "
                     r"[\d.]+ \[[\d.]+, [\d.]+\] \| 2 \| 4 \|", table), table
    assert "Classic MARL" not in table
    # what each run cost, from its status.json: one row per run, a min / median / max line per method
    costs = (tmp_path / "fig4" / "costs.csv").read_text().splitlines()
    assert costs[0] == "cell,method,seed,train_wall_s,train_cpu_s,team_sizes_wall_s,team_sizes_cpu_s" and len(costs) == 3
    assert all(float(v) > 0 for line in costs[1:] for v in line.split(",")[3:]), costs
    assert re.search(r"\| IPPO vmas/navigation \| Random policy \| 2 \| [\d.]+ / [\d.]+ / [\d.]+ \|", table), table
    assert (tmp_path / "fig4" / "fig4.png").stat().st_size > 0
    # each seed's mean per team size: weighted by its episodes, they pool back to the figure's point
    with open(tmp_path / "fig4" / "team_sizes.csv") as f:
        points = {(r["metric"], r["n_agents"]): r for r in csv.DictReader(f) if r["method"] == "Random policy"}
    with open(tmp_path / "fig4" / "team_sizes_by_seed.csv") as f:
        seeds = [r for r in csv.DictReader(f) if r["method"] == "Random policy"]
    assert {(r["metric"], r["n_agents"]) for r in seeds} == set(points)
    for (metric, size), point in points.items():
        rows = [r for r in seeds if (r["metric"], r["n_agents"]) == (metric, size)]
        assert [r["seed"] for r in rows] == ["0", "1"] and sum(int(r["n"]) for r in rows) == int(point["n"])
        assert sum(float(r["mean"]) * int(r["n"]) for r in rows) / int(point["n"]) == pytest.approx(float(point["mean"]))
    curves = aggregate("fig2", runs, tmp_path / "fig2").read_text()
    assert "| IPPO vmas/navigation | Classic MARL | steps_to_complete | 1,200 |" in curves  # the last evaluation
    # Fig. 2 in the paper's two halves; Classic MARL is a direct baseline; no tries, no variants figure
    assert (tmp_path / "fig2" / "fig2a.png").stat().st_size > 0
    assert (tmp_path / "fig2" / "fig2b.png").exists() is False  # none of its methods ran
    assert not (tmp_path / "fig2" / "fig2_variants.png").exists()
    # what the algorithm optimised beside the task's metric, at each run's last evaluation
    returns = (tmp_path / "fig2" / "returns.csv").read_text().splitlines()
    assert [tuple(line.split(",")[1:3]) for line in returns[1:]] == [
        ("Classic MARL", "return"), ("Classic MARL", "steps_to_complete")]
    assert re.search(r"\| IPPO vmas/navigation \| Classic MARL \| return \| -?[\d.]+ \| [\d.]+ \| 2 \| 4 \|", curves), curves
    # each seed's mean beside the pooled one: weighted by its episodes, they pool back to it
    with open(tmp_path / "fig2" / "returns_by_seed.csv") as f:
        by_seed = [row for row in csv.DictReader(f) if row["metric"] == "return"]
    assert [(row["method"], row["seed"]) for row in by_seed] == [("Classic MARL", "0"), ("Classic MARL", "1")]
    pooled_return = float(returns[1].split(",")[3])
    assert sum(float(r["mean"]) * int(r["n"]) for r in by_seed) / sum(int(r["n"]) for r in by_seed) == pytest.approx(
        pooled_return)
    # a method that trains nothing has its one evaluation
    assert re.search(r"\| IPPO vmas/navigation \| Random policy \| return \| -?[\d.]+ \| [\d.]+ \| 2 \| 4 \|", table), table

    # the lane's copies of the runs (kilobytes, no checkpoints) aggregate to the same tables
    # once the run folders, their experiments and checkpoints are gone
    from benchmarl_mates.reproduce.lane import copy_run, find_run

    committed = tmp_path / "measured" / "runs"
    for seed in (0, 1):
        for model in ("layers/mlp", "random"):
            folder = find_run(runs, ["algorithm=ippo", "task=vmas/navigation", f"model={model}", f"seed={seed}",
                                     "scale=ci", "reproduce.figure=fig4"])
            assert folder is not None
            copy_run(folder, committed / folder.relative_to(runs), "abc123")
    assert find_run(runs, ["algorithm=ippo", "model=mates", "seed=0"]) is None
    record = json.loads(next(committed.rglob("committed.json")).read_text())
    assert record["package_commit"] == "abc123"
    assert not list(committed.rglob("*.pt"))
    (tmp_path / "out").rename(tmp_path / "gone")
    for figure in ("fig2", "fig4"):
        again = aggregate(figure, committed, tmp_path / f"{figure}_committed").read_text()
        original = (tmp_path / figure / "table.md").read_text()
        # the same rows; only the folder named in the first line and the costs' paths differ
        assert again.splitlines()[1:] == original.splitlines()[1:], figure


def test_a_run_with_overrides_beyond_its_place_is_labelled_as_a_variant(tmp_path):
    from benchmarl_mates.reproduce.aggregate import name_differing_settings, Run

    def run(*overrides, placed=("algorithm=ippo", "task=vmas/navigation"), scale="mini"):
        folder = tmp_path / str(len(list(tmp_path.iterdir())))
        (folder / ".hydra").mkdir(parents=True)
        given = [f"scale={scale}", "reproduce.figure=fig3", "reproduce.threads=1", *placed, "task.n_agents=8", *overrides]
        (folder / ".hydra" / "config.yaml").write_text(json.dumps({"experiment": {"max_n_frames": 600_000}}))
        (folder / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in given))
        # what Hydra records the run composed: the given choices, else the config's defaults
        choices = {"algorithm": "ippo", "task": "vmas/navigation", **dict(o.split("=", 1) for o in given if o.split("=")[0] in ("algorithm", "task", "model"))}
        (folder / ".hydra" / "hydra.yaml").write_text(json.dumps({"hydra": {"runtime": {"choices": choices}}}))
        (folder / "status.json").write_text(json.dumps({"experiment": str(folder)}))
        return Run(folder)

    plain = run("model=mates", "model.adapter_init=identity", "seed=2")
    assert plain.method == "MATES (identity)"
    tried = run("model=mates", "model.adapter_init=identity", "algorithm.entropy_coef=0.01",
                "+solo.algorithm.entropy_coef=0.0", "seed=0")
    name_differing_settings([plain, tried])  # a method is named by what its runs read and do not share
    assert tried.method == "MATES (identity, algorithm.entropy_coef=0.01, solo.algorithm.entropy_coef=0.0)"
    assert tried.base_method == "MATES" and tried.seed == 0 and tried.is_try
    assert plain.method == "MATES (identity)" and not plain.is_try
    alone = run("model=mates", "model.adapter_init=identity", "algorithm.entropy_coef=0.01", "seed=1")
    name_differing_settings([alone])  # a setting every run of the method shares names nothing
    assert alone.method == "MATES (identity)" and not alone.is_try
    assert run("model=solo", "seed=0").method == "Solo"
    assert not run("model=mates", "model.adapter_init=plain", "seed=1").is_try
    # launched without algorithm= and task=: placed by what it composed (the reproduce defaults)
    default = run("model=mates", "seed=0", placed=())
    assert default.cell == "IPPO vmas/navigation" and default.method == "MATES"
    # another budget is another cell, named with its frames; how often it evaluates names nothing
    longer = run("model=mates", "seed=0", "experiment.max_n_frames=600000", "experiment.evaluation_interval=60000")
    assert longer.cell == "IPPO vmas/navigation, 600,000 frames" and longer.method == "MATES" and not longer.is_try
    # a scale beyond ci and mini names its cells with the frames it composed
    assert run("model=mates", "seed=0", scale="long").cell == "IPPO vmas/navigation, 600,000 frames"
    assert run("model=mates", "seed=0").cell == "IPPO vmas/navigation"
    # discrete actions on VMAS (the Q-value algorithms) are a cell of their own, not a try
    discrete = run("model=mates", "seed=0", "experiment.prefer_continuous_actions=false", placed=("algorithm=iql", "task=vmas/navigation"))
    assert discrete.cell == "IQL vmas/navigation, discrete actions" and discrete.method == "MATES" and not discrete.is_try


def test_the_lane_reads_a_runs_solo_record_and_its_finished_state(tmp_path):
    from benchmarl_mates.reproduce.lane import finished, solo_run_record

    experiment = tmp_path / "experiment"
    experiment.mkdir()
    assert solo_run_record(experiment) is None  # no solo transferred (Classic MARL)
    checkpoint = tmp_path / "cache" / "solo" / "key" / "run" / "checkpoints" / "checkpoint_600.pt"
    (experiment / "prerequisites.json").write_text(json.dumps({"solo": str(checkpoint)}))
    with pytest.raises(FileNotFoundError, match=r"names the solo checkpoint .*, whose run record .*run.json is gone"):
        solo_run_record(experiment)  # not read as 0 frames
    (tmp_path / "cache" / "solo" / "key").mkdir(parents=True)
    (tmp_path / "cache" / "solo" / "key" / "run.json").write_text(json.dumps({"checkpoint": "run/checkpoints/checkpoint_600.pt",
                                                                           "frames": 600}))
    assert solo_run_record(experiment)["frames"] == 600
    run = tmp_path / "run"
    run.mkdir()
    trained = {"trained": True, "experiment": str(run / "experiment")}
    (run / "status.json").write_text(json.dumps({"train_done": True, **trained}))
    assert not finished(run)
    (run / "status.json").write_text(json.dumps({"train_done": True, "team_sizes_done": True, **trained}))
    assert finished(run)


def test_the_lane_skips_the_runs_already_committed_to_the_repository():
    # a new machine (empty --out) goes on where reproduce/measured stands: lane.sh looks each
    # run up among the committed copies first, with the same overrides it launches
    from benchmarl_mates.reproduce.lane import commit_of, find_run, finished

    runs = Path(__file__).parents[1] / "reproduce" / "measured" / "long_isac_navigation" / "runs"
    base = ["scale=long", "reproduce.figure=fig3", "algorithm=isac", "task=vmas/navigation", "task.n_agents=8"]
    slow_actor = find_run(runs, base + ["model=mates", "model.lr=1e-5", "critic_model.lr=5e-4", "seed=0", "reproduce.out=/x"])
    assert slow_actor is not None and finished(slow_actor)
    assert commit_of(slow_actor) == "e4b835ae5c7954fbd407546d5ed2ad8c9596b1a6"
    assert find_run(runs, base + ["model=mates", "seed=0"]) != slow_actor  # the lr overrides name another run
    assert find_run(runs, base + ["model=mates", "seed=7"]) is None
    with pytest.raises(FileNotFoundError, match="not a complete copy"):
        commit_of(runs)


def test_a_resumed_runs_cost_from_an_older_record_is_not_counted_as_the_whole_run(tmp_path):
    # packages before 9bb8d5f recorded a resumed run's last attempt only: 5 min of a 63-min run
    from types import SimpleNamespace

    from benchmarl_mates.reproduce.aggregate import run_costs

    def run(seed, **status):
        return SimpleNamespace(cell="IPPO vmas/discovery_lidar", method="Full fine-tuning", seed=seed,
                               status={"train_wall_s": 3000.0, "train_cpu_s": 2900.0, "team_sizes_wall_s": 40.0,
                                       "team_sizes_cpu_s": 39.0, "iterations_s": 3789.5, **status})

    old = run(0, train_wall_s=315.0, train_cpu_s=311.0, resumed_from=[{"checkpoint": "c.pt", "at": 0}])
    now = run(1, train_attempts=2, resumed_from=[{"checkpoint": "c.pt", "at": 0}])  # costs add up over attempts
    lines = run_costs([old, now, run(2)], tmp_path)
    rows = (tmp_path / "costs.csv").read_text().splitlines()
    assert rows[1].split(",")[3:] == ["", "", "40.0", "39.0"]  # training left blank, the evaluation kept
    assert rows[2].split(",")[3:5] == ["3000.0", "2900.0"] and rows[3].split(",")[3:5] == ["3000.0", "2900.0"]
    assert "| Full fine-tuning | 3 | 50.0 / 50.0 / 50.0 |" in "\n".join(lines)  # 315 s is not its minimum
    assert "not counted for 1 run(s)" in lines[-1] and "Full fine-tuning seed 0: 63.2" in lines[-1]
