"""Slow end-to-end checks (``pytest -m slow``): the reproduction scripts as a user runs them."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_table1_script_reproduces_the_paper_counts(tmp_path):
    result = subprocess.run(
        [sys.executable, str(ROOT / "reproduce" / "table1.py")],
        cwd=tmp_path,
        env={**os.environ, "BENCHMARL_MATES_CACHE": str(tmp_path / "cache")},
        capture_output=True, text=True, timeout=1800,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    for row in (
        "| Classic MARL | 121,542 (100.0%), paper 121,542 | 142,597 (100.0%), paper 142,602",
        "| MATES | 8,931 (7.3%), paper 8,931 | 5,029 (3.5%), paper 5,029 | 8,383 (5.6%), paper 8,383 | 8,189 (3.8%), paper 8,189 | 13,220 (5.9%), paper 13,220 |",
        "| MATES-NH | 1,186 (1.0%), paper 1,186 | 4,772 (3.3%), paper 4,772 | 8,126 (5.4%), paper 8,126 | 7,675 (3.6%), paper 7,675 | 12,706 (5.7%), paper 12,706 |",
        # the second table, every other algorithm at the team of 8 (README's counts)
        "| MATES | 105,555 (60.4%) | 216,917 (75.8%) | 109,651 (61.5%) | 5,287 (3.7%) | 2,386 (3.3%) | 2,386 (3.3%) | 53,459 (43.1%) | 1,186 |",
        "| MATES-NH | — | — | — | 5,030 (3.5%) | — | — | — | — |",
    ):
        assert row in result.stdout, result.stdout


def _script(tmp_path, name, *args, timeout=3000):
    env = {**os.environ, "BENCHMARL_MATES_CACHE": str(tmp_path / "cache"),
           "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    return subprocess.run(["bash", str(ROOT / "reproduce" / name), "--scale", "ci", "--out", str(tmp_path / "out"), *args],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_the_figure_scripts_run_every_cell_at_ci_scale(tmp_path):
    out = tmp_path / "out"
    for figure in ("fig2", "fig3", "fig4"):
        result = _script(tmp_path, f"{figure}.sh")
        assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
        table = (out / figure / "ci" / "table.md").read_text()
        image = "fig2a.png" if figure == "fig2" else f"{figure}.png"  # Fig. 2: (a) direct, (b) expert-guided
        assert (out / figure / "ci" / image).stat().st_size > 0
        assert (out / figure / "ci" / "raw.csv").is_file()
        if figure == "fig2":
            assert (out / figure / "ci" / "fig2b.png").stat().st_size > 0
        cells = {"IPPO vmas/navigation", "IPPO vmas/discovery_lidar", "IPPO pogema/lifelong",
                 "ISAC vmas/navigation", "ISAC vmas/discovery_lidar"}
        for cell in cells:
            assert f"| {cell} |" in table, (figure, cell, table)
        assert "0 failed, 0 pending" in result.stdout
    # fig3 evaluated the runs fig2 trained; fig4 trained only its ablations
    assert "train done before, skipped" in _script(tmp_path, "fig3.sh").stdout
    fig4 = (out / "fig4" / "ci" / "table.md").read_text()
    for method in ("MATES (plain)", "MATES (identity)", "Solo", "Random policy", "Adapter-only", "Frozen random backbone"):
        assert f"| {method} |" in fig4


@pytest.mark.slow
def test_the_submitit_launcher_runs_a_sweep_locally(tmp_path):
    result = _script(tmp_path, "fig4.sh", "--launcher", "submitit_local", "--algorithms", "ippo",
                     "--tasks", "vmas/navigation")
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert list((tmp_path / "out" / "runs" / "ci" / ".submitit").iterdir())
    assert "| IPPO vmas/navigation | Random policy | steps_to_complete | 4 |" in (tmp_path / "out" / "fig4" / "ci" / "table.md").read_text()


def test_the_tries_script_refuses_a_scale_whose_budget_it_does_not_change(tmp_path):
    result = _script(tmp_path, "tries.sh", timeout=60)
    assert result.returncode == 2
    assert "use --scale mini" in result.stderr
    assert not (tmp_path / "out").exists()  # nothing ran


@pytest.mark.slow
def test_the_gpu_cell_script_runs_at_ci_scale_on_the_cpu(tmp_path):
    # about 30 min on 2 cores, most of it POGEMA's three MATES iterations (367-509 s each
    # beside one other job): the limit catches a hang, with room for a busier machine
    result = _script(tmp_path, "gpu_cell.sh", "--device", "cpu", timeout=3600)
    assert result.returncode == 0, result.stderr[-3000:]
    lines = [line for line in result.stdout.splitlines() if ": done, train " in line]
    assert len(lines) == 2 and all("experiment.train_device=cpu" in line for line in lines), result.stdout
    assert any("model=mates," in line for line in lines) and any("model=layers/mlp," in line for line in lines)
    # the mixed case's runs (POGEMA sampled on the CPU), here trained on the CPU too: one run, timed
    (mixed,) = [line for line in result.stdout.splitlines() if "sampled on cpu, trained on cpu: median iteration" in line]
    assert "over 3" in mixed, mixed
