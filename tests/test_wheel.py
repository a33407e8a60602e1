"""The wheel ships what the source tree has: every config yaml of ``conf/`` (as
``benchmarl_mates/conf``), the Hydra plugin, and no
setuptools warning about folders left out of ``packages`` (a later setuptools drops them)."""
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).parents[1]


def test_the_wheel_holds_every_yaml_of_the_source_tree(tmp_path):
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(tmp_path), str(ROOT)],
        capture_output=True, text=True, timeout=600,
    )
    assert built.returncode == 0, built.stderr
    assert "is absent from the `packages` configuration" not in built.stdout + built.stderr
    (wheel,) = tmp_path.glob("benchmarl_mates-*.whl")
    shipped = set(zipfile.ZipFile(wheel).namelist())
    # conf/ at the top of the source tree ships inside the package
    yamls = {f"benchmarl_mates/{p.relative_to(ROOT)}" for p in (ROOT / "conf").rglob("*.yaml")}
    assert yamls and yamls <= shipped
    assert "hydra_plugins/benchmarl_mates/mates_searchpath.py" in shipped
    assert "hydra_plugins/__init__.py" not in shipped  # a namespace package, as Hydra requires
