"""A batched TorchRL environment over pogema 1.4.0 lifelong pathfinding (on_target="restart").

Shapes (B = num_envs, N = num_agents, k = 2 r + 1):
- ``("agents", "observation")``: ``(B, N, 2, k, k)`` float, Follower's observation:
  channel 0 obstacles -1 and the cells of the shortest path to the agent's current goal
  +1 (o_i); channel 1 the agents, the agent itself at the centre (N_i plus itself).
- ``("agents", "action")``: ``(B, N)``, 0 idle, 1 up, 2 down, 3 left, 4 right.
- ``("agents", "reward")``: ``(B, N, 1)``; ``("agents", "info", "goal_reached")``: ``(B, N)``.
- ``done``/``truncated``: ``(B, 1)``, after ``episode_length`` steps.

Obstacles are static: each of the ``num_maps`` maps keeps its distance maps across steps
and episodes; agents are placed anew (fresh seed) at every reset.
"""
from __future__ import annotations

from typing import List, Optional

import numpy as np
import torch
from numpy.lib.stride_tricks import sliding_window_view
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from pogema import GridConfig
from pogema.envs import PogemaLifeLong
from pogema.grid import Grid

from benchmarl_mates.tasks.pogema.paths import PathTables

REWARDS = ("path", "goal")


class _PogemaLifeLongNoObservation(PogemaLifeLong):
    """pogema's lifelong env minus its own per-agent observations, which this wrapper
    replaces with Follower's (pogema would build them on every step for nothing)."""

    def _obs(self):
        return None


class PogemaLifelongEnv(EnvBase):
    """``num_envs`` pogema lifelong instances stepped as one batch, one group ``agents``."""

    def __init__(
        self,
        num_envs: int,
        num_agents: int,
        size: int = 16,
        density: float = 0.3,
        map_name: Optional[str] = None,
        num_maps: int = 4,
        obs_radius: int = 5,
        episode_length: int = 128,
        collision_system: str = "soft",
        reward: str = "path",
        path_reward: float = 0.1,
        seed: int = 0,
        device="cpu",
    ):
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got '{reward}'")
        super().__init__(batch_size=torch.Size([num_envs]), device=device)
        self.num_envs, self.num_agents, self.radius = num_envs, num_agents, obs_radius
        self.episode_length, self.reward, self.path_reward = episode_length, reward, path_reward
        self.collision_system = collision_system
        self._rng = np.random.default_rng(seed)
        self._maps = [self._make_map(size, density, map_name, seed + j) for j in range(num_maps)]
        self._paths: List[Optional[PathTables]] = [None] * num_maps
        self._envs: List[Optional[PogemaLifeLong]] = [None] * num_envs
        self._rows = [None] * num_envs  # (N,) path-table rows of the agents' goals
        self._windows = [None] * num_envs  # (obstacles, agents) k x k window views
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._make_specs()

    # -- maps ---------------------------------------------------------------------
    def _make_map(self, size, density, map_name, seed) -> np.ndarray:
        config = dict(num_agents=self.num_agents, obs_radius=self.radius, seed=int(seed))
        if map_name is not None:
            config["map_name"] = map_name
        else:
            config.update(size=size, density=density)
        try:
            return Grid(GridConfig(**config)).get_obstacles(ignore_borders=True)
        except OverflowError:  # pogema: "Can't create task", naming none of these
            where = f"map_name={map_name}" if map_name is not None else f"size={size}, task.density={density}"
            raise ValueError(
                f"pogema cannot place {self.num_agents} agents and their goals on the map "
                f"(task.{where}, task.num_agents={self.num_agents}): use a larger task.size, a "
                "lower task.density or fewer task.num_agents."
            ) from None

    def _grid_config(self, map_index: int, seed: int) -> GridConfig:
        return GridConfig(
            map=self._maps[map_index].tolist(),
            num_agents=self.num_agents,
            obs_radius=self.radius,
            on_target="restart",
            collision_system=self.collision_system,
            max_episode_steps=self.episode_length,
            seed=seed,
        )

    def _path_tables(self, map_index: int) -> PathTables:
        """The map's path tables, on pogema's grid padded by the observation radius
        (cells outside the map are never reachable)."""
        if self._paths[map_index] is None:
            free = np.pad(self._maps[map_index] == 0, self.radius, constant_values=False)
            self._paths[map_index] = PathTables(free)
        return self._paths[map_index]

    def warm_path_cache(self) -> None:
        """Computes every map's path tables for every goal now (otherwise each goal's table
        is computed when an agent is first sent there: about 2 ms on a 32 x 32 map)."""
        for map_index in range(len(self._maps)):
            self._path_tables(map_index).fill()

    def start(self, i: int, env: PogemaLifeLong) -> None:
        """Resets ``env`` and makes it instance ``i`` (its map: ``i % num_maps``)."""
        env.reset()
        self._envs[i], self._steps[i] = env, 0
        k = 2 * self.radius + 1  # views of pogema's grids, which it updates in place
        self._windows[i] = tuple(
            sliding_window_view(grid, (k, k)) for grid in (env.grid.obstacles, env.grid.positions)
        )

    # -- observations -------------------------------------------------------------
    def _observe(self, i: int, goals_before: Optional[list] = None) -> np.ndarray:
        """Env ``i``'s observation. ``goals_before``: the goals at the last call; only the
        agents whose goal changed get their path-table row looked up again (``None``: all,
        as after a reset)."""
        env, r = self._envs[i], self.radius
        grid = env.grid
        pos = np.asarray(grid.positions_xy)
        tables = self._path_tables(i % len(self._maps))
        if goals_before is None:
            self._rows[i] = np.array([tables.row(goal) for goal in grid.finishes_xy])
        else:
            for agent, (old, new) in enumerate(zip(goals_before, grid.finishes_xy)):
                if old != new:
                    self._rows[i][agent] = tables.row(new)
        rows, cols = pos[:, 0] - r, pos[:, 1] - r
        obstacle_windows, agent_windows = self._windows[i]
        obstacles, agents = obstacle_windows[rows, cols], agent_windows[rows, cols]
        path = tables.path_windows(self._rows[i], pos, r)
        return np.stack([path.astype(np.float32) - obstacles, agents], axis=1)

    # -- TorchRL ------------------------------------------------------------------
    def _make_specs(self):
        b, n, k = self.num_envs, self.num_agents, 2 * self.radius + 1
        self._observation_shape = (b, n, 2, k, k)
        self.observation_spec = Composite(
            agents=Composite(
                observation=Bounded(-1.0, 1.0, shape=self._observation_shape, dtype=torch.float32),
                info=Composite(
                    goal_reached=Categorical(2, shape=(b, n), dtype=torch.bool), shape=(b, n)
                ),
                shape=(b, n),
            ),
            shape=(b,),
        )
        self.action_spec = Composite(
            agents=Composite(action=Categorical(5, shape=(b, n), dtype=torch.int64), shape=(b, n)),
            shape=(b,),
        )
        self.reward_spec = Composite(
            agents=Composite(reward=Unbounded(shape=(b, n, 1)), shape=(b, n)), shape=(b,)
        )
        self.done_spec = Composite(
            done=Categorical(2, shape=(b, 1), dtype=torch.bool),
            terminated=Categorical(2, shape=(b, 1), dtype=torch.bool),
            truncated=Categorical(2, shape=(b, 1), dtype=torch.bool),
            shape=(b,),
        )

    def _set_seed(self, seed: Optional[int]):
        self._rng = np.random.default_rng(seed)

    def _reset(self, tensordict: Optional[TensorDictBase] = None, **kwargs) -> TensorDictBase:
        mask = np.ones(self.num_envs, dtype=bool)
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(self.num_envs).cpu().numpy()
        observations = np.zeros(self._observation_shape, np.float32)
        for i in range(self.num_envs):
            if mask[i] or self._envs[i] is None:
                self.start(i, _PogemaLifeLongNoObservation(
                    self._grid_config(i % len(self._maps), int(self._rng.integers(2**31)))
                ))
            observations[i] = self._observe(i)
        return self._output(observations, np.zeros((self.num_envs, self.num_agents), bool))

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions = tensordict["agents", "action"].cpu().numpy()
        observations = np.empty(self._observation_shape, np.float32)
        rewards = np.zeros((self.num_envs, self.num_agents), np.float32)
        reached = np.zeros((self.num_envs, self.num_agents), bool)
        for i, env in enumerate(self._envs):
            width = env.grid.obstacles.shape[1]
            before = np.asarray(env.grid.positions_xy) @ (width, 1)
            goals = list(env.grid.finishes_xy)
            _, goal_rewards, _, _, _ = env.step(actions[i].tolist())
            after = np.asarray(env.grid.positions_xy) @ (width, 1)
            reached[i] = np.asarray(goal_rewards) > 0
            if self.reward == "goal":
                rewards[i] = reached[i]
            else:  # a step onto the next cell of the shortest path to the goal
                tables = self._paths[i % len(self._maps)]
                next_cell = tables.next[self._rows[i], before]
                rewards[i] = self.path_reward * ((after == next_cell) & (after != before))
            self._steps[i] += 1
            observations[i] = self._observe(i, goals_before=goals)
        out = self._output(observations, reached)
        out.set(("agents", "reward"), torch.as_tensor(rewards, device=self.device).unsqueeze(-1))
        return out

    def _output(self, observations, reached) -> TensorDict:
        # Built unvalidated: the shapes are fixed by the specs above, and TensorDict's
        # checked constructor costs about as much as a pogema step with 64 agents.
        b, n = torch.Size([self.num_envs]), torch.Size([self.num_envs, self.num_agents])
        truncated = torch.as_tensor(self._steps >= self.episode_length, device=self.device).unsqueeze(-1)
        info = TensorDict._new_unsafe({"goal_reached": torch.as_tensor(reached, device=self.device)}, batch_size=n)
        agents = TensorDict._new_unsafe(
            {"observation": torch.as_tensor(observations, device=self.device), "info": info}, batch_size=n
        )
        return TensorDict._new_unsafe(
            {
                "agents": agents,
                "done": truncated.clone(),
                "terminated": torch.zeros_like(truncated),
                "truncated": truncated,
            },
            batch_size=b,
            device=self.device,
        )
