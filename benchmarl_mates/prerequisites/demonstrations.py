"""Demonstrations of the solo expert: transitions (o, a, o') of the frozen solo policy
acting alone in the task's single-agent counterpart, as PegMARL's discriminators need.

Rolled out once, with the policy's deterministic actions by default, and cached as a file
of plain tensors (read back with ``weights_only=True``, written atomically) under a key
of the solo checkpoint's content (sha256), the counterpart config, the number of
transitions, the seed and the action mode. The rollout leaves the random state as it found
it, so a run that rolls them out and its rerun from the cache are initialised alike.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tempfile
from pathlib import Path
from typing import Any, Dict

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl.environments import task_config_registry
from benchmarl.experiment import Experiment

from benchmarl_mates.atomic_write import save_atomically
from benchmarl_mates.digests import file_sha256
from benchmarl_mates.models.solo_network import FrozenBackboneConfig
from benchmarl_mates.prerequisites.run import building_prerequisite, PrerequisiteRun
from benchmarl_mates.prerequisites.settings import preserved_random_state

KEYS = ("observation", "action", "next_observation")


@dataclasses.dataclass
class Demonstrations:
    """Where and how to roll out the solo expert.

    Args:
        solo: the solo phase (task, counterpart config, algorithm, networks, experiment
            settings, seed, cache) whose policy is the expert.
        checkpoint: the solo checkpoint (the phase's, or ``solo.checkpoint``).
        transitions: how many (o, a, o') to keep.
        deterministic: the expert's deterministic actions (else sampled).
    """

    solo: PrerequisiteRun
    checkpoint: str
    transitions: int
    deterministic: bool

    @property
    def path(self) -> Path:
        fields = {
            "checkpoint": file_sha256(self.checkpoint),  # by content: another file under the same name is another key
            "task": self.solo.task_name,
            "task_config": self.solo.task_config,
            "transitions": self.transitions,
            "seed": self.solo.seed,
            "deterministic": self.deterministic,
        }
        digest = hashlib.sha256(json.dumps(fields, sort_keys=True, default=str).encode()).hexdigest()
        name = self.solo.task_name.replace("/", "-")
        return self.solo.cache_dir / "demonstrations" / f"{name}_{self.transitions}_{digest[:12]}.pt"

    def load(self) -> Dict[str, torch.Tensor]:
        """``{observation, action, next_observation}``, each ``(transitions, *per-agent shape)``."""
        path = self.path
        if path.is_file():
            try:
                data = torch.load(path, map_location="cpu", weights_only=True)
                if set(data) == set(KEYS):
                    print(f"[benchmarl-mates] demonstrations reused: {path}", flush=True)
                    return data
            except Exception as error:  # a damaged cache entry is rolled out again
                print(f"[benchmarl-mates] unreadable demonstrations {path} ({error}): rolling out again")
        with preserved_random_state():
            data = self._roll_out()
        path.parent.mkdir(parents=True, exist_ok=True)
        save_atomically(data, path)
        print(f"[benchmarl-mates] demonstrations: {self.transitions} transitions -> {path}", flush=True)
        return data

    @torch.no_grad()
    def _roll_out(self) -> Dict[str, torch.Tensor]:
        solo = self.solo
        task = task_config_registry[solo.task_name].get_task(solo.task_config)
        with tempfile.TemporaryDirectory() as folder, building_prerequisite("demonstrations"):
            expert = Experiment(
                task=task,
                algorithm_config=solo.algorithm_config,
                model_config=_frozen(solo.actor, self.checkpoint),
                critic_model_config=_frozen(solo.critic, self.checkpoint),
                seed=solo.seed,
                config=dataclasses.replace(
                    solo.experiment_config, save_folder=folder, loggers=[], restore_file=None,
                    checkpoint_at_end=False, checkpoint_interval=0,
                ),
            )
            (group,) = expert.group_map
            steps = task.max_steps(expert.test_env)
            env = task.get_env_fun(
                num_envs=math.ceil(self.transitions / steps),
                continuous_actions=expert.continuous_actions,
                seed=solo.seed,
                device=expert.config.sampling_device,
            )()
            mode = ExplorationType.DETERMINISTIC if self.deterministic else ExplorationType.RANDOM
            with set_exploration_type(mode):
                rollout = env.rollout(steps, expert.policy, break_when_any_done=False, auto_cast_to_device=True)
            env.close()
        if rollout[group, "observation"].shape[2] != 1:
            raise ValueError(f"the single-agent counterpart of {solo.task_name} has several agents")
        tensors = {
            "observation": rollout[group, "observation"],
            "action": rollout[group, "action"],
            "next_observation": rollout["next", group, "observation"],
        }
        # (envs, steps, 1 agent, *f) -> (transitions, *f)
        return {k: v.flatten(0, 2)[: self.transitions].contiguous().cpu() for k, v in tensors.items()}


def _frozen(network: Dict[str, Any], checkpoint: str) -> FrozenBackboneConfig:
    return FrozenBackboneConfig(
        backbone=network, checkpoint=checkpoint, train_head=False, random_backbone=False,
        q_slot=None, lr=None, solo_view=None, mask_neighbours=False,  # the counterpart's own N_i
    )
