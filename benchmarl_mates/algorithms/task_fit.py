"""Which algorithms MATES runs under on a task: the one check that needs facts of both
layers (the algorithms' descriptions, the tasks' profiles and action spaces), so it lives
here, above the tasks."""
from __future__ import annotations

from benchmarl_mates.losses import DESCRIPTIONS
from benchmarl_mates.tasks.registry import PROFILES


def check_algorithm_task(algorithm: str, name: str) -> None:
    """Refuses MATES under ``algorithm`` on task ``name`` where it cannot run, before anything
    trains: an action space the algorithm lacks, or the profile's ``refused_algorithms``;
    names the algorithms that do run there."""
    from benchmarl.algorithms import algorithm_config_registry
    from benchmarl.environments import task_config_registry

    if algorithm not in algorithm_config_registry or name not in task_config_registry:
        return
    task = task_config_registry[name]
    # BenchMARL's Task enum -> its TaskClass (what it supports is the class's, not the config's)
    task = task.get_task(config={}) if hasattr(task, "get_task") else task
    profile = PROFILES.get(name)
    refused = dict(profile.refused_algorithms) if profile is not None else {}

    def fits(candidate: str) -> bool:
        config = algorithm_config_registry[candidate]
        return (task.supports_continuous_actions() and config.supports_continuous_actions()) or (
            task.supports_discrete_actions() and config.supports_discrete_actions())

    if algorithm in refused:
        why = refused[algorithm]
    elif not fits(algorithm):
        kinds = [k for k, ok in (("continuous", task.supports_continuous_actions()),
                                 ("discrete", task.supports_discrete_actions())) if ok]
        why = f"{algorithm} does not act in {' or '.join(kinds)} actions, which are the ones {name} has"
    else:
        return
    running = [a for a in DESCRIPTIONS if a not in refused and fits(a)]
    raise ValueError(f"algorithm={algorithm} on task={name}: {why}. On {name} MATES runs under "
                     f"algorithm={'|'.join(running)}.")
