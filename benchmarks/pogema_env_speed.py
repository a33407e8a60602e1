"""POGEMA task speed: environment steps per second of ``task=pogema/lifelong`` (Follower
observation, path channel included) against raw pogema stepping, same map and seed, 64
agents, both measured in this run; optionally MATES training frames per second.

    python benchmarks/pogema_env_speed.py [--agents 64] [--steps 500] [--train]
"""
from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
import torch
from pogema import GridConfig, pogema_v0
from tqdm import tqdm

from benchmarl_mates.tasks.pogema.env import PogemaLifelongEnv


def ours(args) -> float:
    env = PogemaLifelongEnv(
        num_envs=1, num_agents=args.agents, size=args.size, num_maps=1,
        episode_length=args.steps * 3, seed=args.seed,
    )
    td = env.reset()
    rng = torch.Generator().manual_seed(args.seed)
    for _ in range(args.warmup):  # fills the path caches of the goals seen early
        td["agents", "action"] = torch.randint(0, 5, (1, args.agents), generator=rng)
        td = env.step(td)["next"]
    start = time.perf_counter()
    for _ in tqdm(range(args.steps), desc="benchmarl-mates env"):
        td["agents", "action"] = torch.randint(0, 5, (1, args.agents), generator=rng)
        td = env.step(td)["next"]
    return args.steps / (time.perf_counter() - start), env._maps[0]


def raw(args, obstacles) -> float:
    env = pogema_v0(
        GridConfig(
            map=obstacles.tolist(), num_agents=args.agents, obs_radius=5, on_target="restart",
            collision_system="soft", max_episode_steps=args.steps * 3, seed=args.seed,
        )
    )
    env.reset()
    rng = np.random.default_rng(args.seed)
    for _ in range(args.warmup):
        env.step(rng.integers(0, 5, args.agents).tolist())
    start = time.perf_counter()
    for _ in tqdm(range(args.steps), desc="raw pogema"):
        env.step(rng.integers(0, 5, args.agents).tolist())
    return args.steps / (time.perf_counter() - start)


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
    parser.add_argument("--steps", type=int, default=500)
    parser.add_argument("--warmup", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--train", action="store_true")
    args = parser.parse_args()
    ours_sps, obstacles = ours(args)
    raw_sps = raw(args, obstacles)
    print(f"benchmarl-mates pogema/lifelong: {ours_sps:.0f} env steps/s ({args.agents} agents)")
    print(f"raw pogema (own observations):   {raw_sps:.0f} env steps/s")
    print(f"ratio: {ours_sps / raw_sps:.2f}x of raw")
    if args.train:
        print(f"MATES training: {training_fps(args):.0f} agent-frames/s")


if __name__ == "__main__":
    main()
