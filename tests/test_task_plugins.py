"""A user's own task from the user's own package (examples/own_task), found through the
``benchmarl_mates.tasks`` entry points: trained with MATES through ``benchmarl.run``; a
counterpart that breaks the paper's condition and a plugin that fails to import are refused."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).parent.parent / "examples" / "own_task"


def _install(package: Path, site: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                           "--target", str(site), str(package)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def _variant(tmp_path: Path, name: str, replacements) -> Path:
    """A copy of the example package with its text replaced (another task, another package)."""
    package = tmp_path / name
    shutil.copytree(EXAMPLE, package)
    for path in package.rglob("*"):
        if path.is_file():
            text = path.read_text()
            for old, new in replacements:
                text = text.replace(old, new)
            path.write_text(text)
    return package


def _run(tmp_path: Path, sites, *overrides):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(str(s) for s in sites)}
    return subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "experiment=ci",
                           f"experiment.save_folder={tmp_path}", *overrides],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def user_site(tmp_path_factory):
    """The example package, and a copy whose counterpart shows fewer lidar rays, installed
    into a folder of their own (the test's Python is left as it was)."""
    tmp = tmp_path_factory.mktemp("plugins")
    site = tmp / "site"
    _install(EXAMPLE, site)
    broken = _variant(tmp, "broken", [("crowded_navigation", "narrow_navigation"), ("crowded-navigation", "narrow-navigation"),
                                      ("CROWDED_NAVIGATION", "NARROW_NAVIGATION"),
                                      ('{**config, "n_agents": 1}', '{**config, "n_agents": 1, "n_lidar_rays": 6}')])
    (broken / "crowded_navigation").rename(broken / "narrow_navigation")
    _install(broken, site)
    return site


def test_a_users_task_trains_with_mates_through_benchmarl_run(tmp_path, user_site):
    result = _run(tmp_path, [user_site], "task=vmas/crowded_navigation", "task.n_agents=4")
    assert result.returncode == 0, result.stderr[-3000:]
    assert "solo phase: ippo on the single-agent counterpart of vmas/crowded_navigation" in result.stdout
    assert "agents: trainable 5,029 of 147,369 (3.4%): adapter 4,772, frozen 142,340, value_head 257" in result.stdout
    # the profile's metrics are logged at every evaluation
    (steps,) = tmp_path.rglob("scalars/eval_agents_steps_to_complete.csv")
    assert len(steps.read_text().split()) == 2  # the ci experiment's two evaluations


def test_a_counterpart_that_breaks_the_papers_condition_is_refused_before_training(tmp_path, user_site):
    result = _run(tmp_path, [user_site], "task=vmas/narrow_navigation", "task.n_agents=4",
                  f"solo.cache_dir={tmp_path / 'cache'}")
    assert result.returncode != 0
    assert ("vmas/narrow_navigation's single-agent counterpart (its TaskProfile.counterpart) breaks MATES' "
            "condition: its observation 'agents/observation' has per-agent shape [12], the team's [18]") in result.stderr
    assert not (tmp_path / "cache").exists() and not list(tmp_path.rglob("*.pt"))


def test_a_plugin_that_fails_to_import_is_named_not_skipped(tmp_path, user_site):
    package = tmp_path / "failing"
    (package / "failing_task").mkdir(parents=True)
    (package / "failing_task" / "__init__.py").write_text("import a_module_nobody_installed\n")
    (package / "pyproject.toml").write_text(
        '[build-system]\nrequires = ["setuptools>=61"]\nbuild-backend = "setuptools.build_meta"\n'
        '[project]\nname = "failing-task"\nversion = "0.1.0"\n'
        '[project.entry-points."benchmarl_mates.tasks"]\nfailing = "failing_task:TASK"\n'
    )
    site = tmp_path / "site"
    _install(package, site)
    result = _run(tmp_path, [user_site, site], "task=vmas/crowded_navigation")
    assert result.returncode != 0
    assert ("The benchmarl_mates.tasks plugin 'failing' (failing_task:TASK, from failing-task) failed to load: "
            "ModuleNotFoundError: No module named 'a_module_nobody_installed'. Fix that package, or uninstall it.") in result.stderr


def test_the_example_plugin_imported_before_this_package_works(user_site):
    code = ("import crowded_navigation\n"
            "from benchmarl_mates.tasks.registry import profile_of\n"
            "print(profile_of('vmas/crowded_navigation').headline)\n")
    done = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(user_site)},
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "steps_to_complete"


def test_the_check_command_passes_the_example_plugin_and_names_a_broken_counterpart(tmp_path, user_site):
    env = {**os.environ, "PYTHONPATH": str(user_site)}

    def check(task):
        return subprocess.run([sys.executable, "-m", "benchmarl_mates.check", f"task={task}", "task.n_agents=4"],
                              cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)

    done = check("vmas/crowded_navigation")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "[check]   N_i          12  6-17" in done.stdout and "all checks passed" in done.stdout
    broken = check("vmas/narrow_navigation")
    assert broken.returncode == 1
    assert "problem: vmas/narrow_navigation's single-agent counterpart (its TaskProfile.counterpart) breaks" in broken.stderr
