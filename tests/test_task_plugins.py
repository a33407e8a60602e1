"""A user's own task from the user's own package (examples/own_task), found through the
``benchmarl_mates.tasks`` entry points: trained with MATES through ``benchmarl.run``; a
counterpart that breaks the paper's condition and a plugin that fails to import are refused."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarl_mates.tasks.plugins import MatesTask, TaskPluginError
from benchmarl_mates.tasks.vmas import NAVIGATION_PROFILE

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


@pytest.mark.parametrize("changes, message", [
    ({"name": "vmas/other"}, r"name='vmas/other' is not its task's BenchMARL name 'vmas/navigation'"),
    ({"task": "vmas/navigation"}, r"task='vmas/navigation' is not a BenchMARL Task enum member"),
    ({"profile": {}}, r"profile=\{\} is not a benchmarl_mates.tasks.profile.TaskProfile"),
    ({"defaults": {"max_steps": 100}}, r"its defaults have no 'n_agents' \(the profile's team_key\)"),
])
def test_a_declaration_that_cannot_work_is_refused_with_its_source(changes, message):
    from benchmarl.environments import VmasTask

    fields = {"name": "vmas/navigation", "task": VmasTask.NAVIGATION, "defaults": {"n_agents": 3},
              "profile": NAVIGATION_PROFILE, **changes}
    with pytest.raises(TaskPluginError, match=r"The benchmarl_mates.tasks plugin 'mine' \(m:T\): " + message):
        MatesTask(**fields).check("'mine' (m:T)")


class _EntryPoint:
    """An entry point of the ``benchmarl_mates.tasks`` group, as importlib gives it."""

    def __init__(self, name, declared, value="users_package:TASK"):
        self.name, self.value, self.dist, self._declared = name, value, None, declared

    def load(self):
        return self._declared


def _declared(**changes):
    from benchmarl.environments import VmasTask

    fields = {"name": "vmas/dispersion", "task": VmasTask.DISPERSION, "defaults": {}, "profile": NAVIGATION_PROFILE,
              "extends": True, **changes}
    return MatesTask(**fields)


def _load(monkeypatch, *declared):
    from benchmarl.environments import task_config_registry

    from benchmarl_mates.tasks import plugins
    from benchmarl_mates.tasks.registry import SHIPPED_TASKS

    monkeypatch.setattr(plugins, "REGISTERED", {})
    monkeypatch.setattr(plugins, "entry_points", lambda group: [_EntryPoint(f"p{i}", d) for i, d in enumerate(declared)])
    return plugins.load_task_plugins(task_config_registry, shipped=SHIPPED_TASKS)


@pytest.mark.parametrize("changes, message", [
    # this package's own task: never replaced, extends or not
    ({"name": "vmas/navigation", "task": "NAVIGATION"},
     r"names task 'vmas/navigation', which benchmarl-mates ships with its own profile: a plugin cannot replace it"),
    # BenchMARL's: only on purpose
    ({"extends": False, "defaults": {"n_agents": 4}},
     r"names task 'vmas/dispersion', which BenchMARL has already: give your task a name of its own, or, .* extends=True"),
    ({"defaults": {"n_agents": 7}},
     r"with extends=True, and defaults that differ from BenchMARL's: n_agents=7 \(BenchMARL's 4\)\. An extended task keeps "
     r"BenchMARL's yaml"),
    ({"defaults": {"n_agents": 4, "n_lidar_rays": 12}},
     r"with extends=True, and fields BenchMARL's config of it lacks: \['n_lidar_rays'\]"),
    ({"name": "vmas/crowded_navigation2", "task": "CROWDED"},
     r"names task 'vmas/crowded_navigation2', with extends=True, but BenchMARL has no such task: drop extends"),
])
def test_a_plugin_never_silently_replaces_or_half_applies_a_task(monkeypatch, changes, message):
    from benchmarl.environments import Task, VmasTask

    if changes.get("task") == "NAVIGATION":
        changes["task"] = VmasTask.NAVIGATION
    if changes.get("task") == "CROWDED":
        changes["task"] = Task("CrowdedTask2", {"CROWDED_NAVIGATION2": None}).CROWDED_NAVIGATION2
        changes["task"].__class__.env_name = staticmethod(lambda: "vmas")
    with pytest.raises(TaskPluginError, match=message):
        _load(monkeypatch, _declared(**changes))


def test_a_plugin_that_extends_a_benchmarl_task_gives_it_a_profile_and_keeps_its_yaml(monkeypatch):
    from benchmarl.environments import VmasTask

    (loaded,) = _load(monkeypatch, _declared(defaults={"n_agents": 4}))
    assert loaded.task is VmasTask.DISPERSION and loaded.extends


def test_a_plugin_module_importing_this_package_first_is_loaded_by_the_next_registration(monkeypatch):
    # importing the plugin's module before benchmarl_mates: it is mid-import when this package
    # registers, so it is left for the next register(), not failed as a circular import
    import types
    from importlib.machinery import ModuleSpec

    module = types.ModuleType("users_package")
    module.__spec__ = ModuleSpec("users_package", None)
    module.__spec__._initializing = True
    monkeypatch.setitem(sys.modules, "users_package", module)
    assert _load(monkeypatch, _declared(defaults={})) == []
    module.__spec__._initializing = False
    assert [t.name for t in _load(monkeypatch, _declared(defaults={}))] == ["vmas/dispersion"]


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
