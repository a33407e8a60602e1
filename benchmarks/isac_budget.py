"""Which ISAC budget learns VMAS Navigation on this machine? Solo ISAC (one agent: the solo
phase MATES transfers) or Classic ISAC (a team) under named budgets, each judged by the
paper's task metric on BenchMARL's evaluations during training (deterministic actions).

    python benchmarks/isac_budget.py [--team 1] [--frames 240000] [--budgets temperature1 alpha0.1]
        [--seeds 0 1] [--jobs 2] [--tag more]

A budget is SAC updates per 6,000-frame batch, learning rate, SAC's initial temperature
(``algorithm.alpha_init``; BenchMARL learns it from 1.0) and whether that temperature is
held fixed (``algorithm.fixed_alpha``). Each (budget, seed) runs in its own spawned process
with torch threads = cores // jobs. Writes
benchmarks/results/isac_budget_team<N>[_<tag>].{json,png}.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import tempfile
import time
from pathlib import Path
from typing import Dict, List

#: name -> (updates per batch, lr, alpha_init, fixed_alpha)
BUDGETS = {
    "temperature1": (200, 5e-4, 1.0, False),  # the mini budget with SAC's initial temperature 1 (did not learn)
    # BenchMARL's defaults; the 1,000-update budgets take about 5x as long per batch
    "benchmarl": (1000, 5e-5, 1.0, False),
    "updates1000": (1000, 5e-4, 1.0, False),
    "alpha0.1": (200, 5e-4, 0.1, False),
    "alpha0.01": (200, 5e-4, 0.01, False),
    "updates1000_alpha0.1": (1000, 5e-4, 0.1, False),
    "alpha0.01_lr1e-4": (200, 1e-4, 0.01, False),
    "alpha0.01_updates400": (400, 5e-4, 0.01, False),
    "alpha0.01_fixed": (200, 5e-4, 0.01, True),
}
SETTINGS = ("updates", "lr", "alpha_init", "fixed_alpha")
METRICS = ("completion", "steps_to_complete", "return")


def overrides(budget: str, seed: int, args, folder: str) -> List[str]:
    updates, lr, alpha, fixed = BUDGETS[budget]
    return [
        "algorithm=isac", "model=layers/mlp", "task=vmas/navigation", "experiment=mates",
        f"task.n_agents={args.team}", f"experiment.max_n_frames={args.frames}",
        f"experiment.off_policy_n_optimizer_steps={updates}", f"experiment.lr={lr}",
        f"algorithm.alpha_init={alpha}", f"algorithm.fixed_alpha={fixed}", f"experiment.evaluation_interval={args.eval_every}",
        f"experiment.evaluation_episodes={args.episodes}", "experiment.create_json=True",
        "experiment.checkpoint_at_end=False", f"experiment.save_folder={folder}", f"seed={seed}",
    ]


def evaluations(folder: Path) -> List[Dict[str, float]]:
    """``[{frames, completion, steps_to_complete, return}]``: the means of each evaluation."""
    from benchmarl_mates.reproduce.aggregate import evaluation_steps

    return [{"frames": s["step_count"], **{m: sum(s[m]) / len(s[m]) for m in METRICS}} for s in evaluation_steps(folder)]


def run_budget(budget: str, seed: int, args) -> Dict:
    """Trains one budget at one seed in this (spawned) process; its evaluations and wall time."""
    import torch

    torch.set_num_threads(args.threads)
    from benchmarl.hydra_config import load_experiment_from_hydra

    from benchmarl_mates.compose import compose_config
    from benchmarl_mates.tasks.registry import profile_of

    cfg = compose_config(overrides(budget, seed, args, tempfile.mkdtemp(prefix=f"isac_{budget}_s{seed}_")))
    experiment = load_experiment_from_hydra(cfg, task_name="vmas/navigation",
                                            callbacks=profile_of("vmas/navigation").callbacks())
    start = time.perf_counter()
    experiment.run()
    wall = time.perf_counter() - start
    experiment.close()
    return {"budget": budget, "seed": seed, "settings": dict(zip(SETTINGS, BUDGETS[budget])),
            "wall_s": wall, "evaluations": evaluations(Path(experiment.folder_name))}


def _run(item):
    return run_budget(*item)


def plot(results: List[Dict], out: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(METRICS), figsize=(5 * len(METRICS), 3.4))
    for result in results:
        xs = [e["frames"] for e in result["evaluations"]]
        for axis, metric in zip(axes, METRICS):
            axis.plot(xs, [e[metric] for e in result["evaluations"]], marker="o", markersize=3, label=f"{result['budget']}, seed {result['seed']}")
            axis.set_xlabel("frames")
            axis.set_ylabel(metric.replace("_", " "))
    axes[-1].legend(fontsize=7)
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(out, dpi=110)
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--team", type=int, default=1, help="1: the solo phase; 8: the paper's team")
    parser.add_argument("--frames", type=int, default=240_000)
    parser.add_argument("--eval-every", type=int, default=24_000)
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--budgets", nargs="+", default=["temperature1", "alpha0.1", "alpha0.01"],
                        choices=list(BUDGETS))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--threads", type=int, default=None, help="per job; default cores // jobs")
    parser.add_argument("--tag", default="", help="output name suffix, so that runs do not overwrite each other")
    args = parser.parse_args()
    args.threads = args.threads or max(1, len(os.sched_getaffinity(0)) // args.jobs)
    items = [(b, seed, args) for b in args.budgets for seed in args.seeds]
    print(f"{len(args.budgets)} budgets x {len(args.seeds)} seeds, {args.jobs} jobs x {args.threads} threads, team {args.team}", flush=True)
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    stem = out / (f"isac_budget_team{args.team}" + (f"_{args.tag}" if args.tag else ""))
    context = multiprocessing.get_context("spawn")
    results = []
    with context.Pool(args.jobs, maxtasksperchild=1) as pool:
        for result in pool.imap_unordered(_run, items):
            last = result["evaluations"][-1]
            print(f"{result['budget']}, seed {result['seed']}: {result['wall_s'] / 60:.1f} min, last evaluation "
                  + ", ".join(f"{m} {last[m]:.3f}" for m in METRICS), flush=True)
            results.append(result)
            results.sort(key=lambda r: (args.budgets.index(r["budget"]), r["seed"]))
            write(results, args, stem)  # after each budget: a stopped run keeps the finished ones
    print(f"wrote {stem}.json and .png")


def write(results: List[Dict], args, stem: Path) -> None:
    from benchmarl_mates.atomic_write import write_text_atomically

    write_text_atomically(stem.with_suffix(".json"), json.dumps({"args": vars(args), "results": results}, indent=1))
    plot(results, stem.with_suffix(".png"), f"Classic ISAC, Navigation, {args.team} agent(s)")


if __name__ == "__main__":
    main()
