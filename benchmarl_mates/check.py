"""Whether MATES can run on a task, without training: the task and its single-agent
counterpart are built and held to the paper's condition, its N_i mask checked, its metrics
computed on a random episode, and its features split into o_i and N_i as a table.

    python -m benchmarl_mates.check task=<name> [algorithm=ippo] [task.<field>=...]

Any override ``benchmarl.run`` takes is taken (``algorithm=ippo model=mates`` unless given). Each check
prints one line; a problem names the profile field (``TaskProfile.<field>``) or the setting
that fixes it, and the command exits 1 after the first one. Random actions, seed 0, two
environments, one episode each (at most ``tasks.neighbours.MAX_CHECK_STEPS`` steps): seconds.
The same mask and counterpart checks run before any training (``algorithms/common.py``).
"""
from __future__ import annotations

import math
import sys
from typing import Dict, List, Optional, Sequence

import torch
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from benchmarl.environments import task_config_registry
from benchmarl.hydra_config import load_algorithm_config_from_hydra, load_experiment_config_from_hydra

from benchmarl_mates.compose import compose_config
from benchmarl_mates.hydra_callbacks import check_job_task
from benchmarl_mates.models.solo_network import model_config_from_dict
from benchmarl_mates.tasks.counterpart import check_counterpart
from benchmarl_mates.tasks.metrics import first_episode
from benchmarl_mates.tasks.neighbours import (
    CHECK_ENVS, check_mask_in_counterpart, check_steps, index_ranges, moved, neighbour_mask, observed,
)
from benchmarl_mates.tasks.profile import acts_continuous, TaskProfile
from benchmarl_mates.tasks.registry import profile_of

#: the observation key MATES adapts (``MatesAlgorithm.solo_view``)
OBSERVATION = "observation"


class CheckFailed(Exception):
    """One check's problem; the message is the line printed."""


def _say(line: str) -> None:
    print(f"[check] {line}", flush=True)


def feature_table(mask: torch.Tensor) -> List[str]:
    """The rows of the o_i / N_i split of one per-agent observation (mask: True at N_i)."""
    rows = [f"{'part':<6} {'features':>8}  positions"]
    for part, where in (("o_i", ~mask), ("N_i", mask)):
        rows.append(f"{part:<6} {int(where.sum()):>8}  {', '.join(index_ranges(where))}")
    return rows


def _metrics(profile: TaskProfile, rollout, config: Dict) -> Dict[str, float]:
    """The profile's episode metrics of each env's first episode, checked: a dict of
    finite scalar tensors holding the headline."""
    values: Dict[str, List[float]] = {}
    for episode in rollout.unbind(0):
        table = profile.episode_metrics(first_episode(episode), config)
        if not isinstance(table, dict) or profile.headline not in table:
            names = sorted(table) if isinstance(table, dict) else type(table).__name__
            raise CheckFailed(f"TaskProfile.episode_metrics gave {names}, without the headline "
                              f"'{profile.headline}' (TaskProfile.headline): return a dict holding it.")
        unknown = sorted(set(profile.lower_is_better) - set(table))
        if unknown:
            raise CheckFailed(f"TaskProfile.lower_is_better names {unknown}, which episode_metrics does not give "
                              f"(it gives {sorted(table)}): list only metrics it returns.")
        for name, value in table.items():
            if not isinstance(value, torch.Tensor) or value.numel() != 1 or not math.isfinite(float(value)):
                raise CheckFailed(f"TaskProfile.episode_metrics' '{name}' is {value!r}: each metric must be a "
                                  "finite scalar tensor of the episode (it gets the episode's rollout, BenchMARL's "
                                  "keys, and the task config).")
            values.setdefault(name, []).append(float(value))
    return {name: sum(v) / len(v) for name, v in values.items()}


def run_checks(overrides: Sequence[str]) -> None:
    """Every check of the module docstring on the task ``overrides`` compose; raises
    :class:`CheckFailed` at the first problem."""
    defaults = [f"{group}={value}" for group, value in (("algorithm", "ippo"), ("model", "mates"))
                if not any(o.startswith(f"{group}=") for o in overrides)]
    try:
        config = compose_config([*defaults, *overrides])
        check_job_task(config)  # the method, the algorithm on the task, the task's fields
        name = config.hydra.runtime.choices.task
        profile = profile_of(name)
    except (ValueError, ConfigCompositionException) as error:
        raise CheckFailed(str(error).splitlines()[0]) from None
    task_config = OmegaConf.to_container(config.task, resolve=True)
    task = task_config_registry[name].get_task(task_config)
    algorithm = config.hydra.runtime.choices.algorithm
    continuous = acts_continuous(task, load_algorithm_config_from_hydra(config.algorithm),
                                 load_experiment_config_from_hydra(config.experiment).prefer_continuous_actions)
    _say(f"task={name} under algorithm={algorithm}: {'continuous' if continuous else 'discrete'} actions, "
         f"team of {task_config[profile.team_key]} (task.{profile.team_key})")
    try:
        model_config_from_dict(profile.solo_network())
    except Exception as error:
        raise CheckFailed(f"TaskProfile.solo_network gave no model config BenchMARL can build "
                          f"({type(error).__name__}: {error}).") from None
    env = task.get_env_fun(num_envs=CHECK_ENVS, continuous_actions=continuous, seed=0, device="cpu")()
    try:
        groups = task.group_map(env)
        if len(groups) != 1:
            raise CheckFailed(f"the task has {len(groups)} agent groups ({sorted(groups)}): MATES adapts one group's "
                              "observations; give the task one group (BenchMARL's group_map).")
        (group,) = groups
        observation_spec, action_spec = task.observation_spec(env), task.action_spec(env)
        if (group, OBSERVATION) not in observation_spec.keys(True, True):
            raise CheckFailed(f"the task's group '{group}' has no '{OBSERVATION}' key (it has "
                              f"{sorted(observation_spec[group].keys())}): MATES adapts '{group}/{OBSERVATION}'.")
        shape = tuple(observation_spec[group, OBSERVATION].shape[1:])
        steps = check_steps(task.max_steps(env))
        team = observed(env, (group, OBSERVATION), shape, steps)
        rollout = env.rollout(steps, break_when_any_done=False)
    finally:
        env.close()
    try:
        check_counterpart(task, groups, observation_spec, action_spec, continuous)
    except ValueError as error:
        raise CheckFailed(str(error)) from None
    _say(f"counterpart (TaskProfile.counterpart): one agent, the team's observation {list(shape)} and actions: ok")
    if profile.neighbours is None:
        raise CheckFailed(f"{name}: TaskProfile.neighbours is not set, so N_i's place is unknown: MATES' adapter still "
                          "runs, the Solo baseline and the solo-view start do not; set it to the mask of N_i.")
    where = f"{name} ({group}/{OBSERVATION})"
    try:
        mask = neighbour_mask(profile, task_config, shape, where)
        alone = check_mask_in_counterpart(task, group, shape, mask, where, continuous)
    except ValueError as error:
        raise CheckFailed(str(error)) from None
    _say(f"N_i (TaskProfile.neighbours): {int(mask.sum())} of {mask.numel()} features, constant in "
         f"{CHECK_ENVS} whole counterpart episodes of random actions: ok")
    for row in feature_table(mask):
        _say(f"  {row}")
    still = ~moved(alone) & ~mask
    if still.any():
        _say(f"note: o_i features {', '.join(index_ranges(still))} never moved in the counterpart's episodes, so "
             "they were not tested for belonging to N_i")
    quiet = ~moved(team) & mask
    if bool(quiet.all()):
        raise CheckFailed(f"{where}: N_i never changed in {CHECK_ENVS} team episodes of {steps} steps: the mask "
                          "(TaskProfile.neighbours) is not where the task shows other agents, or they never come "
                          "into view at this team size.")
    if quiet.any():
        _say(f"note: N_i features {', '.join(index_ranges(quiet))} never changed in the team's episodes")
    metrics = _metrics(profile, rollout, task_config)
    shown = ", ".join(f"{k}={v:.4g}" for k, v in metrics.items())
    _say(f"metrics (TaskProfile.episode_metrics) of random-action episodes: {shown}; headline "
         f"'{profile.headline}': ok")


def main(argv: Optional[Sequence[str]] = None) -> int:
    overrides = list(sys.argv[1:] if argv is None else argv)
    if not overrides or overrides[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if overrides else 2
    if not any(o.startswith("task=") for o in overrides):
        print("[check] name the task: python -m benchmarl_mates.check task=<name> (e.g. task=vmas/navigation)",
              file=sys.stderr)
        return 2
    try:
        run_checks(overrides)
    except CheckFailed as problem:
        print(f"[check] problem: {problem}", file=sys.stderr, flush=True)
        return 1
    _say("all checks passed: MATES can run on this task")
    return 0


if __name__ == "__main__":
    sys.exit(main())
