"""A user's own task for MATES, declared in the user's own package and found the way Python
plugins are found: the entry-point group ``benchmarl_mates.tasks``.

    # the user's pyproject.toml
    [project.entry-points."benchmarl_mates.tasks"]
    crowded_navigation = "my_package.mates_task:TASK"

    # my_package/mates_task.py
    TASK = MatesTask(
        name="vmas/crowded_navigation",       # task=vmas/crowded_navigation
        task=MyVmasTask.CROWDED_NAVIGATION,   # a BenchMARL Task enum member
        defaults={"max_steps": 100, "n_agents": 8, ...},  # task.* and their values
        profile=TaskProfile(counterpart=..., solo_network=..., episode_metrics=..., headline=..., neighbours=...),
    )

``register()`` (run by ``python -m benchmarl.run`` through this package's Hydra plugin)
loads every entry point of the group: the task joins BenchMARL's ``task_config_registry``
and Hydra's config store, its profile this package's (``tasks/registry.py``). A plugin that
fails to load stops registration, named with its error (it is not skipped); one that is
not a :class:`MatesTask`, or names a task BenchMARL or this package already has, is
refused. The paper's condition on the counterpart is checked on the built task, before
anything trains (``tasks/counterpart.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Dict, List, Mapping

from benchmarl.environments import Task

from benchmarl_mates.tasks.profile import TaskProfile

#: the entry-point group a user's package declares its tasks in
ENTRY_POINT_GROUP = "benchmarl_mates.tasks"


class TaskPluginError(ImportError):
    """A ``benchmarl_mates.tasks`` plugin that cannot be used; the message names it."""


@dataclass(frozen=True)
class MatesTask:
    """A task MATES can run, from outside this package.

    Args:
        name: BenchMARL's name of the task, ``"<env>/<task>"`` (``task=<name>``): the task
            enum's ``env_name()`` and its member's name in lower case.
        task: the BenchMARL ``Task`` enum member (its ``associated_class()`` builds the env).
        defaults: the task config's fields and default values (what a yaml in BenchMARL's
            ``conf/task/<env>/<task>.yaml`` would hold; ``task.<field>=`` overrides them).
        profile: what MATES needs to know of the task (``tasks/profile.py``).
    """

    name: str
    task: Task
    defaults: Mapping[str, Any]
    profile: TaskProfile

    def check(self, source: str) -> None:
        """Refuses a declaration that cannot work, naming ``source`` (the entry point)."""
        def refuse(why: str):
            raise TaskPluginError(f"The {ENTRY_POINT_GROUP} plugin {source}: {why}")

        if not isinstance(self.task, Task):
            refuse(f"task={self.task!r} is not a BenchMARL Task enum member.")
        own = f"{self.task.env_name()}/{self.task.name.lower()}"
        if self.name != own:
            refuse(f"name='{self.name}' is not its task's BenchMARL name '{own}' (env_name()/member name).")
        if not isinstance(self.profile, TaskProfile):
            refuse(f"profile={self.profile!r} is not a benchmarl_mates.tasks.profile.TaskProfile.")
        if self.profile.team_key not in self.defaults:
            refuse(f"its defaults have no '{self.profile.team_key}' (the profile's team_key), so no team size.")


def load_task_plugins(taken: Mapping[str, Any]) -> List[MatesTask]:
    """Every task declared in the ``benchmarl_mates.tasks`` entry points, checked; ``taken``:
    BenchMARL's task registry (name -> Task), where a plugin's name must be new or its own."""
    found: Dict[str, MatesTask] = {}
    for point in entry_points(group=ENTRY_POINT_GROUP):
        source = f"'{point.name}' ({point.value}, from {point.dist.name if point.dist else 'an unknown package'})"
        try:
            declared = point.load()
        except Exception as error:
            raise TaskPluginError(
                f"The {ENTRY_POINT_GROUP} plugin {source} failed to load: {type(error).__name__}: "
                f"{error}. Fix that package, or uninstall it."
            ) from error
        if not isinstance(declared, MatesTask):
            raise TaskPluginError(
                f"The {ENTRY_POINT_GROUP} plugin {source} is {type(declared).__name__}, not a "
                "benchmarl_mates.tasks.plugins.MatesTask: point the entry point at one."
            )
        declared.check(source)
        if declared.name in found or (declared.name in taken and taken[declared.name] is not declared.task):
            raise TaskPluginError(
                f"The {ENTRY_POINT_GROUP} plugin {source} names task '{declared.name}', which "
                "exists already: give the task a name of its own."
            )
        found[declared.name] = declared
    return list(found.values())
