"""POGEMA task speed: environment steps per second of ``task=pogema/lifelong`` (Follower
observation, path channel included) against raw pogema stepping with its own
observations, same map, seed and actions, 64 agents, both measured in this run.

    python benchmarks/pogema_env_speed.py [--agents 64] [--steps 2000] [--runs 5] [--threads N] [--train]

Each run builds both sides afresh and times them in alternating chunks of steps (a
change of machine speed during the run hits both), and prints their ratio;
the summary gives min / median / max over the runs. The path tables are cached per goal
(``tasks/pogema/paths.py``): a goal's table is computed the first time an agent is sent
there. A long training run is in the warm regime (every goal cell seen), so the headline
ratio is measured with the cache filled first (``warm_path_cache``, its cost printed);
``--cold`` measures from an empty cache, where the ratio depends on how many new goals
the timed window happens to meet.
"""
from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import numpy as np
import torch
from pogema import GridConfig, pogema_v0
from tqdm import tqdm

from benchmarl_mates.tasks.pogema.env import PogemaLifelongEnv


def actions(args) -> np.ndarray:
    """The same random actions for both sides: ``(warmup + steps, agents)``."""
    return np.random.default_rng(args.seed).integers(0, 5, (args.warmup + args.steps, args.agents))


class Ours:
    """This package's env, one instance, stepped through TorchRL's ``step``."""

    def __init__(self, args, n_steps: int):
        self.env = PogemaLifelongEnv(
            num_envs=1, num_agents=args.agents, size=args.size, num_maps=1,
            episode_length=n_steps + 1, seed=args.seed,
        )
        self.td = self.env.reset()
        start = time.perf_counter()
        if not args.cold:
            self.env.warm_path_cache()
        self.fill_s = time.perf_counter() - start

    def step(self, moves: np.ndarray) -> None:
        self.td["agents", "action"] = torch.as_tensor(moves).unsqueeze(0)
        self.td = self.env.step(self.td)["next"]


class Raw:
    """pogema's own lifelong env (its observations built) on the same obstacles."""

    def __init__(self, args, obstacles: np.ndarray, n_steps: int):
        self.env = pogema_v0(
            GridConfig(
                map=obstacles.tolist(), num_agents=args.agents, obs_radius=5,
                on_target="restart", collision_system="soft", max_episode_steps=n_steps + 1,
                seed=args.seed,
            )
        )
        self.env.reset()

    def step(self, moves: np.ndarray) -> None:
        self.env.step(moves.tolist())


def one_run(args, moves: np.ndarray):
    """Steps per second of both sides, timed in alternating chunks of ``args.chunk`` steps
    (so that a change of machine speed during the run hits both); the cache fill time."""
    ours = Ours(args, len(moves))
    raw = Raw(args, ours.env._maps[0], len(moves))
    for t in range(args.warmup):
        ours.step(moves[t])
        raw.step(moves[t])
    spent = {"ours": 0.0, "raw": 0.0}
    for begin in range(args.warmup, len(moves), args.chunk):
        for name, side in (("ours", ours), ("raw", raw)):
            start = time.perf_counter()
            for t in range(begin, min(begin + args.chunk, len(moves))):
                side.step(moves[t])
            spent[name] += time.perf_counter() - start
    return args.steps / spent["ours"], args.steps / spent["raw"], ours.fill_s


def training_fps(args) -> float:
    from benchmarl_mates.compose import experiment_from_overrides

    experiment = experiment_from_overrides(
        [
            "algorithm=ippo", "model=mates", "task=pogema/lifelong", "experiment=mates",
            f"task.num_agents={args.agents}", f"task.size={args.size}",
            "experiment.max_n_iters=2", "experiment.max_n_frames=null",
            "experiment.on_policy_collected_frames_per_batch=1280",
            "experiment.on_policy_n_envs_per_worker=10", "experiment.on_policy_n_minibatch_iters=1",
            "experiment.on_policy_minibatch_size=128", "experiment.evaluation=False",
            "+solo.experiment.max_n_iters=1", f"experiment.save_folder={tempfile.mkdtemp()}",
        ]
    )
    start = time.perf_counter()
    experiment.run()
    return experiment.total_frames * args.agents / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", type=int, default=64)
    parser.add_argument("--size", type=int, default=32)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--warmup", type=int, default=200)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--chunk", type=int, default=50, help="steps per alternating chunk")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--threads", type=int, default=len(os.sched_getaffinity(0)),
        help="torch threads (default: the cores this process may use)",
    )
    parser.add_argument("--cold", action="store_true", help="do not fill the path cache first")
    parser.add_argument("--train", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    moves = actions(args)
    ratios = []
    for run in tqdm(range(args.runs), desc="runs"):
        ours_sps, raw_sps, fill = one_run(args, moves)
        ratios.append(ours_sps / raw_sps)
        tqdm.write(
            f"run {run}: benchmarl-mates {ours_sps:.0f} env steps/s, raw pogema {raw_sps:.0f} "
            f"env steps/s, ratio {ratios[-1]:.2f}"
            + ("" if args.cold else f" (path cache filled in {fill:.2f} s)")
        )
    print(
        f"pogema/lifelong / raw pogema, {args.agents} agents, {args.size}x{args.size}, "
        f"{'cold' if args.cold else 'warm'} path cache, {args.threads} threads, {args.runs} runs: "
        f"min {min(ratios):.2f} / median {statistics.median(ratios):.2f} / max {max(ratios):.2f}"
    )
    if args.train:
        print(f"MATES training: {training_fps(args):.0f} agent-frames/s")


if __name__ == "__main__":
    main()
