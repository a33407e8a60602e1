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
    ):
        assert row in result.stdout, result.stdout
