"""Task metrics of the paper (Section V), not rewards: VMAS Navigation's steps until every
agent is on its goal, completion rate and collisions; held-out deterministic episodes."""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl.experiment import Experiment


@dataclass
class NavigationMetrics:
    """Means over ``episodes`` held-out episodes.

    ``steps_to_goal``: steps until all agents are on their goals, over completed episodes
    (``nan`` if none); ``completion``: share of episodes completed within ``max_steps``;
    ``collisions``: agent-agent collisions (pairs x steps) per episode; ``reward``: summed
    mean agent reward per episode."""

    episodes: int
    completion: float
    steps_to_goal: float
    collisions: float
    reward: float

    def __str__(self) -> str:
        return (
            f"completed {100 * self.completion:.0f}% of {self.episodes} episodes, "
            f"{self.steps_to_goal:.1f} steps to goal, {self.collisions:.1f} collisions, "
            f"reward {self.reward:.2f}"
        )


@torch.no_grad()
def navigation_metrics(experiment: Experiment, episodes: int = 30, seed: int = 1000) -> NavigationMetrics:
    """Rolls ``experiment``'s policy deterministically on fresh Navigation episodes."""
    task = experiment.task
    env = task.get_env_fun(
        num_envs=episodes,
        continuous_actions=experiment.continuous_actions,
        seed=seed,
        device=experiment.config.sampling_device,
    )()
    max_steps = task.config["max_steps"]
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        rollout = env.rollout(max_steps, experiment.policy, break_when_any_done=False)
    # VMAS ends an episode when every agent is on its goal and at max_steps, with the
    # same flags: an episode completes if it ends before its last step (one that would
    # complete exactly on the last step is counted as not completed).
    done = rollout["next", "done"].squeeze(-1)  # (episodes, steps)
    # Episodes that end early are reset inside the rollout: count until the first end.
    first_done = torch.where(
        done.any(-1), done.float().argmax(-1), torch.full_like(done[:, 0], max_steps, dtype=torch.long)
    )
    alive = torch.arange(done.shape[1], device=done.device) <= first_done.unsqueeze(-1)
    penalty = task.config.get("agent_collision_penalty", -1.0)
    collision_rew = rollout["next", "agents", "info", "agent_collisions"].squeeze(-1)
    collisions = (collision_rew.sum(-1) / penalty / 2 * alive).sum(-1)
    reward = (rollout["next", "agents", "reward"].squeeze(-1).mean(-1) * alive).sum(-1)
    completed = first_done + 1 < max_steps
    steps = (first_done + 1).float()
    env.close()
    return NavigationMetrics(
        episodes=episodes,
        completion=completed.float().mean().item(),
        steps_to_goal=steps[completed].mean().item() if completed.any() else float("nan"),
        collisions=collisions.mean().item(),
        reward=reward.mean().item(),
    )
