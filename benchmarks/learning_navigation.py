"""Does MATES learn? MATES, MATES-NH, Classic MARL, Solo and the expert-guided baselines
(PegMARL, R2BC) on VMAS Navigation (IPPO), same multi-agent frames and seed, judged by
the paper's task metrics on held-out episodes.

    python benchmarks/learning_navigation.py [--frames 120000] [--solo-frames 300000]
        [--agents 8] [--lr 5e-5] [--adapter-init identity] [--minibatch-iters 10]

Writes benchmarks/results/learning_navigation.{json,png}. The solo phase runs once
(cached) and is shared by MATES, MATES-NH, Solo and PegMARL (its demonstrations); R2BC's
expert is Classic MARL trained with the same frames (cached).
"""
from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from benchmarl_mates.compose import experiment_from_overrides  # noqa: E402
from benchmarl_mates.metrics import held_out_metrics  # noqa: E402

METHODS = {
    "Solo": "solo", "Classic MARL": "layers/mlp", "MATES": "mates", "MATES-NH": "mates_nh",
    "PegMARL": "pegmarl", "R2BC": "r2bc",
}


def overrides(model: str, args, folder: str):
    common = [
        "algorithm=ippo", f"model={model}", "task=vmas/navigation", "experiment=mates",
        f"task.n_agents={args.agents}", f"experiment.max_n_frames={args.frames}",
        f"experiment.on_policy_n_minibatch_iters={args.minibatch_iters}",
        f"experiment.evaluation_interval={args.frames}", "experiment.checkpoint_at_end=False",
        f"experiment.save_folder={folder}", f"seed={args.seed}",
    ]
    if model not in ("layers/mlp", "r2bc"):
        common += [f"+solo.experiment.max_n_frames={args.solo_frames}"]
    if model.startswith("mates"):
        common += [f"model.adapter_init={args.adapter_init}"]
    # The solo phase (and its key) takes the experiment's settings: methods that share the
    # solo expert set the learning rate on their models; R2BC's expert is Classic MARL,
    # trained with Classic MARL's settings.
    if model in ("layers/mlp", "r2bc"):
        common += [f"experiment.lr={args.lr}"]
    else:
        common += [f"model.lr={args.lr}"]
    return common


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120_000)
    parser.add_argument("--solo-frames", type=int, default=300_000)
    parser.add_argument("--agents", type=int, default=8)
    parser.add_argument("--lr", type=float, default=5e-5)
    parser.add_argument("--adapter-init", default="identity")
    parser.add_argument("--minibatch-iters", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    args = parser.parse_args()
    folder = tempfile.mkdtemp(prefix="mates_learning_")
    results = {}
    for method in args.methods:
        print(f"== {method}", flush=True)
        experiment = experiment_from_overrides(overrides(METHODS[method], args, folder))
        if method != "Solo":
            experiment.run()
        table = held_out_metrics(experiment, episodes=args.episodes, seed=args.seed + 1000)
        results[method] = {name: values.mean().item() for name, values in table.items()}
        print(f"{method}: {results[method]}", flush=True)

    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    payload = {"settings": vars(args), "results": results}
    (out / "learning_navigation.json").write_text(json.dumps(payload, indent=1))
    fields = ["completion", "steps_to_complete", "collisions"]
    figure, axes = plt.subplots(1, len(fields), figsize=(4 * len(fields), 3.2))
    for axis, field in zip(axes, fields):
        axis.bar(list(results), [r[field] for r in results.values()], color="tab:green")
        axis.set_title(field.replace("_", " "))
        axis.tick_params(axis="x", rotation=30)
    figure.suptitle(f"Navigation, {args.agents} agents, {args.frames:,} frames, IPPO, seed {args.seed}")
    figure.tight_layout()
    figure.savefig(out / "learning_navigation.png", dpi=110)
    print("\n| method | completion | steps to complete | collisions |\n|---|---|---|---|")
    for method, r in results.items():
        print(f"| {method} | {100 * r['completion']:.0f}% | {r['steps_to_complete']:.1f} | {r['collisions']:.1f} |")
    print(f"written to {out}")


if __name__ == "__main__":
    main()
