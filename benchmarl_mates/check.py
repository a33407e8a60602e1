"""Whether MATES can run on a task, without training: the task and its single-agent
counterpart are built and held to the paper's condition, its N_i mask checked, its metrics
computed on a random episode, and its features split into o_i and N_i as a table.

    python -m benchmarl_mates.check task=<name> [algorithm=ippo] [task.<field>=...]

Any override ``benchmarl.run`` takes is taken (``algorithm=ippo model=mates`` unless given). Each check
prints one line; a problem names the profile field (``TaskProfile.<field>``) or the setting
that fixes it, and the command exits 1 after the first one. Random actions, environments and
torch seeded 0 (two checks print the same), two environments, one episode each (at most
``tasks.neighbours.MAX_CHECK_STEPS`` steps): seconds. The run's own option checks run first.
The same mask, counterpart and metric checks run before any training of a plugin's task
(``prerequisites/step.py``). Last, the run is built as ``benchmarl.run`` builds it, with
training off (in a scratch folder): every input it reads (``solo.checkpoint``,
``model.checkpoint``, ``solo.policy``, the cached solo phase...) gets the checks a run gives
it, in the same words; a prerequisite not yet in the cache is said, not trained.
"""
from __future__ import annotations

import sys
import tempfile
from typing import List, Optional, Sequence

import torch
from hydra.errors import ConfigCompositionException
from omegaconf import open_dict, OmegaConf

from benchmarl.environments import task_config_registry
from benchmarl.hydra_config import load_experiment_from_hydra

from benchmarl_mates.compose import compose_config
from benchmarl_mates.hydra_callbacks import check_job_task
from benchmarl_mates.models.solo_network import model_config_from_dict
from benchmarl_mates.option_checks import check_algorithm, check_experiment, trained_frames
from benchmarl_mates.prerequisites.run import training_forbidden, TrainingForbidden
from benchmarl_mates.tasks.counterpart import check_counterpart
from benchmarl_mates.tasks.metrics import random_episode_metrics
from benchmarl_mates.tasks.neighbours import (
    CHECK_ENVS, check_mask_in_counterpart, check_mask_in_team, check_steps, counterpart_envs, index_ranges,
    neighbour_mask, observed, team_of_one,
)
from benchmarl_mates.tasks.profile import acts_continuous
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


def run_checks(overrides: Sequence[str]) -> None:
    """Every check of the module docstring on the task ``overrides`` compose; raises
    :class:`CheckFailed` at the first problem."""
    defaults = [f"{group}={value}" for group, value in (("algorithm", "ippo"), ("model", "mates"))
                if not any(o.startswith(f"{group}=") for o in overrides)]
    torch.manual_seed(0)  # the random actions: the same check prints the same numbers
    try:
        config = compose_config([*defaults, *overrides])
        # the method, the algorithm on the task, the task's fields, and the run's plan: its own option checks
        plan = check_job_task(config)
        name = config.hydra.runtime.choices.task
        profile = profile_of(name)
        algorithm_config, experiment_config = plan.algorithm_config, plan.built.config
        if not plan.checked:  # BenchMARL's own algorithm: the option checks of a MATES run on its numbers
            check_experiment(experiment_config)
            check_algorithm(algorithm_config)
            trained_frames(experiment_config, algorithm_config.on_policy())
    except (ValueError, TypeError, OSError, ConfigCompositionException) as error:
        raise CheckFailed(str(error).splitlines()[0]) from None
    for note in plan.notes:
        _say(f"note: {note}")
    task_config = OmegaConf.to_container(config.task, resolve=True)
    task = task_config_registry[name].get_task(task_config)
    algorithm = config.hydra.runtime.choices.algorithm
    continuous = acts_continuous(task, algorithm_config, experiment_config.prefer_continuous_actions)
    _say(f"task={name} under algorithm={algorithm}: {'continuous' if continuous else 'discrete'} actions, "
         f"team of {task_config[profile.team_key]} (task.{profile.team_key})")
    alone_line = team_of_one(task_config[profile.team_key])
    if alone_line:
        raise CheckFailed(f"task.{profile.team_key}={task_config[profile.team_key]}: {alone_line}; check the team you "
                          f"train (task.{profile.team_key}=2 or more).")
    try:
        model_config_from_dict(profile.solo_network())
    except Exception as error:
        raise CheckFailed(f"TaskProfile.solo_network gave no model config BenchMARL can build "
                          f"({type(error).__name__}: {error}).") from None
    try:
        env = task.get_env_fun(num_envs=CHECK_ENVS, continuous_actions=continuous, seed=0, device="cpu")()
    except ValueError as error:  # the task's own words (a POGEMA map too small for its team)
        raise CheckFailed(str(error).splitlines()[0]) from None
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
        alone_envs = counterpart_envs(task_config[profile.team_key])
        alone = check_mask_in_counterpart(task, group, shape, mask, where, continuous, envs=alone_envs)
    except ValueError as error:
        raise CheckFailed(str(error)) from None
    _say(f"N_i (TaskProfile.neighbours): {int(mask.sum())} of {mask.numel()} features, constant in "
         f"{alone_envs} whole counterpart episodes of random actions: ok")
    for row in feature_table(mask):
        _say(f"  {row}")
    try:
        notes = check_mask_in_team(alone, team, mask, where, steps)
    except ValueError as error:
        raise CheckFailed(str(error)) from None
    for note in notes:
        _say(f"note: {note}")
    try:
        metrics = random_episode_metrics(rollout, profile.episode_metrics, task_config, profile.headline,
                                         profile.lower_is_better)
    except ValueError as error:
        raise CheckFailed(str(error)) from None
    shown = ", ".join(f"{k}={v:.4g}" for k, v in metrics.items())
    _say(f"metrics (TaskProfile.episode_metrics) of random-action episodes: {shown}; headline "
         f"'{profile.headline}': ok")
    check_build(config)


def check_build(config) -> None:
    """The run of the job ``config``, built as ``benchmarl.run`` builds it with training off,
    in a scratch folder; a prerequisite not in the cache is said (a run trains it first), any
    refusal of a run is :class:`CheckFailed` in its words."""
    with tempfile.TemporaryDirectory(prefix="mates_check_") as scratch:
        with open_dict(config):
            config.experiment.save_folder, config.experiment.loggers = scratch, []
        try:
            with training_forbidden("the check trains nothing: a run of these overrides trains it first, after "
                                    "which the check builds the whole run"):
                experiment = load_experiment_from_hydra(config, task_name=config.hydra.runtime.choices.task)
        except TrainingForbidden as missing:
            _say(f"note: {missing}")
            return
        except (ValueError, OSError) as error:
            raise CheckFailed(str(error).splitlines()[0]) from None
        experiment.close()
    _say("the run, built as benchmarl.run builds it (nothing trained): ok")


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
