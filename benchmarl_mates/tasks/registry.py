"""The tasks MATES knows, by BenchMARL task name ("env/task"): one line per task."""
from __future__ import annotations

from typing import Dict

from benchmarl_mates.option_checks import check_options
from benchmarl_mates.tasks.plugins import load_task_plugins
from benchmarl_mates.tasks.pogema.task import LIFELONG_PROFILE
from benchmarl_mates.tasks.profile import require_team, TaskProfile
from benchmarl_mates.tasks.vmas import DISCOVERY_LIDAR_PROFILE, DISCOVERY_HINT, NAVIGATION_PROFILE

PROFILES: Dict[str, TaskProfile] = {
    "vmas/navigation": NAVIGATION_PROFILE,
    "vmas/discovery_lidar": DISCOVERY_LIDAR_PROFILE,
    "pogema/lifelong": LIFELONG_PROFILE,
}

#: the tasks this package ships (a plugin cannot replace their profiles)
SHIPPED_TASKS = frozenset(PROFILES)

#: Why a near miss has no profile, and what to use instead.
HINTS: Dict[str, str] = {"vmas/discovery": DISCOVERY_HINT}


def profile_of(name: str) -> TaskProfile:
    """The profile of task ``name``; a task without one stops here with the fix."""
    if name not in PROFILES:  # a plugin imported before this package registers now
        register_task_plugins()
    if name in PROFILES:
        return PROFILES[name]
    raise ValueError(
        f"Task '{name}' has no single-agent counterpart in benchmarl_mates (known: "
        f"{sorted(PROFILES)}). {HINTS.get(name, '')} To give it one, declare a MatesTask with its "
        "TaskProfile in your own package's benchmarl_mates.tasks entry points (README: 'MATES on your own "
        "task'; extends=True for a task BenchMARL has), and check it with python -m benchmarl_mates.check "
        f"task={name}. Otherwise train a solo policy on your own single-agent version and pass its "
        "checkpoint as solo.checkpoint=<path> (and its network as model.backbone)."
    )


#: the default config of each task with a profile, as its yaml (or its plugin) gives it
DEFAULTS: Dict[str, Dict] = {}


def register_task_plugins() -> None:
    """A user's own tasks, from their packages' ``benchmarl_mates.tasks`` entry points
    (``tasks/plugins.py``): each profile joins :data:`PROFILES`; a new task (not
    ``extends``) joins BenchMARL's task registry and Hydra's config store, with its defaults
    as its yaml. Run by the package's ``register()`` and by :func:`profile_of`."""
    from benchmarl.environments import task_config_registry
    from hydra.core.config_store import ConfigStore

    for plugin in load_task_plugins(task_config_registry, shipped=SHIPPED_TASKS):
        PROFILES[plugin.name] = plugin.profile
        if plugin.extends:  # BenchMARL's task and yaml, with a profile
            continue
        task_config_registry[plugin.name] = plugin.task
        DEFAULTS[plugin.name] = dict(plugin.defaults)
        environment, task = plugin.name.split("/")
        ConfigStore.instance().store(name=task, group=f"task/{environment}", node=dict(plugin.defaults))


def task_defaults(name: str) -> Dict:
    """Task ``name``'s default config (read once)."""
    if name not in DEFAULTS:
        from benchmarl.environments import task_config_registry

        DEFAULTS[name] = dict(task_config_registry[name].get_from_yaml().config)
    return DEFAULTS[name]


def check_task_config(name: str, config: Dict) -> None:
    """Checks the team size, every field of the profile's ``fields`` as ``task.<field>`` and
    runs its config check, if the package knows task ``name`` (else nothing)."""
    if name in PROFILES:
        profile = PROFILES[name]
        require_team(config, profile.team_key, name)
        check_options("task", config, {k: v for k, v in profile.fields.items() if k in config},
                      optional=profile.optional_fields, examples=task_defaults(name))
        profile.check_config(config)
