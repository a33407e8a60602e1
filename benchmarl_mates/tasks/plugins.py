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
not a :class:`MatesTask` is refused. A name never silently replaces a task: one of this
package's tasks is refused; one of BenchMARL's is refused unless the declaration says
``extends=True`` (then it adds a profile to BenchMARL's task, whose yaml stays its
config: defaults that differ from it, or fields it lacks, are refused). A plugin module
that is itself importing this package (imported before it) is loaded by the next
``register()`` (every Hydra composition runs one; so does ``profile_of`` before refusing a
name). The paper's condition on the counterpart is checked on the built task, before
anything trains (``tasks/counterpart.py``).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Collection, Dict, List, Mapping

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
        extends: ``True`` to give a profile to a task BenchMARL already has (``name`` is
            its name, ``task`` its own enum member); its config stays BenchMARL's yaml.
    """

    name: str
    task: Task
    defaults: Mapping[str, Any]
    profile: TaskProfile
    extends: bool = False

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
        if not self.extends and self.profile.team_key not in self.defaults:
            refuse(f"its defaults have no '{self.profile.team_key}' (the profile's team_key), so no team size.")


#: the plugins registered so far, by task name (a later ``register()`` finds them again)
REGISTERED: Dict[str, MatesTask] = {}


def _importing(value: str) -> bool:
    """Whether the entry point ``module:attr``'s module is being imported right now (it
    imports this package before it has defined its task: the import-order case)."""
    module = sys.modules.get(value.split(":")[0].strip())
    return bool(getattr(getattr(module, "__spec__", None), "_initializing", False))


def _check_name(declared: MatesTask, source: str, taken: Mapping[str, Any], shipped: Collection[str]) -> None:
    """Refuses a name that would replace a task silently (see the module's docstring)."""
    def refuse(why: str):
        raise TaskPluginError(f"The {ENTRY_POINT_GROUP} plugin {source} names task '{declared.name}', {why}")

    name = declared.name
    if name in shipped:
        refuse("which benchmarl-mates ships with its own profile: a plugin cannot replace it. Give your task a "
               "name of its own (a Task enum member of your own).")
    if name not in taken:
        if declared.extends:
            refuse("with extends=True, but BenchMARL has no such task: drop extends (it is a new task).")
        return
    if not declared.extends:
        refuse("which BenchMARL has already: give your task a name of its own, or, to give BenchMARL's own task a "
               "profile on purpose, declare it with extends=True.")
    if taken[name] is not declared.task:
        refuse(f"with extends=True, but task={declared.task!r} is not BenchMARL's {taken[name]!r}: extend BenchMARL's "
               "own enum member, or give your task a name of its own.")
    yaml = dict(taken[name].get_from_yaml().config)
    if declared.profile.team_key not in yaml:
        refuse(f"with extends=True, but BenchMARL's config of it has no '{declared.profile.team_key}' (the profile's "
               "team_key), so no team size: set the profile's team_key to its team-size field.")
    unknown = sorted(set(declared.defaults) - set(yaml))
    differ = sorted(k for k in declared.defaults if k in yaml and declared.defaults[k] != yaml[k])
    if unknown or differ:
        said = []
        if unknown:
            said.append(f"fields BenchMARL's config of it lacks: {unknown}")
        if differ:
            said.append("defaults that differ from BenchMARL's: "
                        + ", ".join(f"{k}={declared.defaults[k]!r} (BenchMARL's {yaml[k]!r})" for k in differ))
        refuse(f"with extends=True, and {'; '.join(said)}. An extended task keeps BenchMARL's yaml as its config: "
               "leave those out of defaults (set them per run with task.<field>=...), or give your task a name "
               "and an enum member of its own to have defaults of its own.")


def load_task_plugins(taken: Mapping[str, Any], shipped: Collection[str] = ()) -> List[MatesTask]:
    """Every task declared in the ``benchmarl_mates.tasks`` entry points, checked; ``taken``:
    BenchMARL's task registry (name -> Task), ``shipped``: this package's task names. A
    plugin registered by an earlier call is returned again as it was."""
    found: Dict[str, MatesTask] = {}
    for point in entry_points(group=ENTRY_POINT_GROUP):
        source = f"'{point.name}' ({point.value}, from {point.dist.name if point.dist else 'an unknown package'})"
        if _importing(point.value):
            continue  # it is importing this package: the next register() loads it, complete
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
        if declared.name in found:
            raise TaskPluginError(
                f"The {ENTRY_POINT_GROUP} plugin {source} names task '{declared.name}', which another plugin "
                f"({found[declared.name].task!r}) names too: give each task a name of its own.")
        if REGISTERED.get(declared.name) is not declared:
            _check_name(declared, source, taken, shipped)
        found[declared.name] = declared
    REGISTERED.update(found)
    return list(found.values())
