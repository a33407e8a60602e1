"""A task's single-agent counterpart, built from its profile, and the paper's condition on
it: the same task with one agent, whose observation is the team's with N_i empty (the same
keys and per-agent shapes) and whose actions are the team's. MATES' adapter maps the team's
observation into that format, so a counterpart that breaks it is refused before anything
trains, with the reason (for a user's own task profile, ``tasks/plugins.py``, above all).
"""
from __future__ import annotations

from typing import Dict, List

from benchmarl.environments.common import TaskClass

from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of


def counterpart_task(task: TaskClass) -> TaskClass:
    """The single-agent counterpart of a built multi-agent task, as a BenchMARL task."""
    config = profile_of(task_name(task)).counterpart(dict(task.config))
    return type(task)(name=task.name, config=config)


def _per_agent_shapes(spec) -> Dict[str, List[int]]:
    return {"/".join(key): list(leaf.shape[1:]) for key, leaf in spec.items(True, True)}


def check_counterpart(
    task: TaskClass,
    group_map: Dict[str, List[str]],
    observation_spec,
    action_spec,
    continuous_actions: bool,
) -> None:
    """Refuses a counterpart of ``task`` that is not the team's task with one agent (the
    team's ``group_map`` and grouped, per-agent specs)."""
    name = task_name(task)
    counterpart = counterpart_task(task)
    env = counterpart.get_env_fun(num_envs=1, continuous_actions=continuous_actions, seed=0, device="cpu")()
    try:
        groups = counterpart.group_map(env)
        problems = []
        if sorted(groups) != sorted(group_map):
            problems.append(f"its agent groups {sorted(groups)} are not the team's {sorted(group_map)}")
        problems += [f"it has {len(agents)} agents in group '{group}'" for group, agents in groups.items() if len(agents) != 1]
        if not problems:
            solo = (_per_agent_shapes(counterpart.observation_spec(env)), _per_agent_shapes(counterpart.action_spec(env)))
            team = (_per_agent_shapes(observation_spec), _per_agent_shapes(action_spec))
            for what, theirs, ours in zip(("observation", "action"), solo, team):
                for key in sorted(set(theirs) | set(ours)):
                    if theirs.get(key) != ours.get(key):
                        problems.append(f"its {what} '{key}' has per-agent shape {theirs.get(key)}, the team's {ours.get(key)}")
    finally:
        env.close()
    if problems:
        raise ValueError(
            f"{name}'s single-agent counterpart (its TaskProfile.counterpart) breaks MATES' condition: "
            f"{'; '.join(problems)}. The counterpart must be the same task with one agent, whose "
            "observation is the team's with N_i empty (the same keys and per-agent shapes) and "
            "whose actions are the team's: fix the profile's counterpart (or the task)."
        )
