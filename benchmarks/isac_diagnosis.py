"""Why does MATES under ISAC lose the solo competence in its first updates? Measured per
collected batch, before the batch trains, on MATES variants at the ISAC mini scale:

- the Q side: SAC's TD loss (``loss_qvalue``) of the Q-networks on this batch, against
  the same loss of the solo Q-networks on one-agent transitions of the counterpart (the
  data they were trained on: MATES' model at one agent is the solo network exactly);
- the actor side: ``loss_actor``, the mean Q the actor climbs (``-loss_actor - alpha *
  entropy``), the temperature, the norm of the actor adapter's gradient, and where that
  gradient pushes the adapted observation: the gradient of the adapter's output bias is
  the sum over samples of dL/d(o~), split into the own features o_i and N_i;
- the evaluation after each batch (completion, collisions at the training team size).

    python benchmarks/isac_diagnosis.py [--task vmas/navigation] [--seeds 0 1 2]
        [--variants identity q_held warmup solo_view] [--batches 4] [--jobs 2]

Variants: ``identity`` (the default adapter), ``q_held`` (the Q side's optimizer removed:
Q adapters and heads hold their start), ``warmup`` (``algorithm.critic_warmup_frames``
= 2 batches), ``solo_view`` (``model.adapter_init=solo_view``), ``solo_view_warmup``,
``slow_actor`` / ``slower_actor`` (the actor adapter at 5e-5 / 1e-5, the Q side at 5e-4),
``slow_actor_solo_view``.
Each (variant, seed) runs in its own spawned process at one thread; the solo phase comes
from the cache of the reproduce jobs (same settings, so the same key; runs of this script
before it set the solo phase's evaluation interval trained their own). Writes
benchmarks/results/isac_diagnosis_<task>.{json,png}.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing
import tempfile
from pathlib import Path
from typing import Dict, List

import torch

BATCH = 6_000
VARIANTS = {
    "identity": [],
    "q_held": [],  # the Q optimizer is removed after the experiment is built
    "warmup": [f"algorithm.critic_warmup_frames={2 * BATCH}"],
    "solo_view": ["model.adapter_init=solo_view"],
    "solo_view_warmup": ["model.adapter_init=solo_view", f"algorithm.critic_warmup_frames={2 * BATCH}"],
    # a slower actor: the actor adapter at a tenth (a fiftieth) of the Q side's learning rate
    "slow_actor": ["model.lr=5e-5", "critic_model.lr=5e-4"],
    "slower_actor": ["model.lr=1e-5", "critic_model.lr=5e-4"],
    "slow_actor_solo_view": ["model.lr=5e-5", "critic_model.lr=5e-4", "model.adapter_init=solo_view"],
    # SAC's temperature held at the scale's initial 0.01 (BenchMARL's fixed_alpha), a tenth of it
    "fixed_temperature": ["algorithm.fixed_alpha=true"],
    "fixed_small_temperature": ["algorithm.fixed_alpha=true", "algorithm.alpha_init=0.001"],
}
SAMPLES = 1024


def overrides(task: str, seed: int, batches: int, folder: str, extra: List[str], n_agents: int) -> List[str]:
    """A reproduce job's ISAC mini-scale composition (``scale=mini``) of MATES."""
    return [
        "scale=mini", "algorithm=isac", "model=mates", f"task={task}", f"task.n_agents={n_agents}",
        f"seed={seed}", f"experiment.max_n_frames={batches * BATCH}", f"experiment.evaluation_interval={BATCH}",
        # the solo phase evaluates as a reproduce job's does, so that its best checkpoint and
        # cache key are theirs
        "+solo.experiment.evaluation_interval=12000",
        "experiment.checkpoint_at_end=False", f"experiment.save_folder={folder}", *extra,
    ]


def _build(task, seed, batches, extra, n_agents=8):
    from benchmarl_mates.compose import experiment_from_overrides

    folder = tempfile.mkdtemp(prefix="isac_diagnosis_")
    return experiment_from_overrides(overrides(task, seed, batches, folder, extra, n_agents), config_name="reproduce")


def _sample(experiment, batch, generator):
    """``SAMPLES`` transitions of a collected ``batch``, processed as BenchMARL's training does."""
    (group,) = experiment.group_map
    flat = experiment.algorithm.process_batch(group, batch.clone()).reshape(-1)
    return flat[torch.randint(flat.numel(), (SAMPLES,), generator=generator)]


def measure_batch(experiment, batch, own, generator) -> Dict[str, float]:
    """The Q side and the actor side on ``SAMPLES`` transitions of ``batch`` (no update)."""
    (group,) = experiment.group_map
    loss = experiment.losses[group]
    sample = _sample(experiment, batch, generator).to(experiment.config.train_device)
    values = loss(sample)
    actor = [(k, p) for k, p in loss.actor_network_params.flatten_keys(".").items() if p.requires_grad]
    grads = torch.autograd.grad(values["loss_actor"], [p for _, p in actor])
    output_bias = [g for (k, _), g in zip(actor, grads) if k.endswith("bias")][-1]
    alpha, entropy = values["alpha"].item(), values["entropy"].item()
    return {
        "loss_qvalue": values["loss_qvalue"].item(),
        "loss_actor": values["loss_actor"].item(),
        "q_climbed": -values["loss_actor"].item() - alpha * entropy,
        "alpha": alpha,
        "entropy": entropy,
        "actor_grad_norm": torch.sqrt(sum((g ** 2).sum() for g in grads)).item(),
        "push_own": output_bias[own].norm().item(),
        "push_neighbours": output_bias[~own].norm().item(),
    }


def one_agent_td(task: str, seed: int, checkpoint: str) -> float:
    """``loss_qvalue`` of the solo Q-networks on a batch of one-agent counterpart transitions."""
    experiment = _build(task, seed, 1, [f"solo.checkpoint={checkpoint}"], n_agents=1)
    batch = next(iter(experiment.collector)).detach()
    (group,) = experiment.group_map
    generator = torch.Generator().manual_seed(seed)
    value = experiment.losses[group](_sample(experiment, batch, generator))["loss_qvalue"].item()
    experiment.close()
    return value


def run(item) -> Dict:
    variant, task, seed, batches = item
    torch.set_num_threads(1)
    from benchmarl.experiment.callback import Callback

    from benchmarl_mates.tasks.metrics import episode_table
    from benchmarl_mates.tasks.registry import profile_of

    experiment = _build(task, seed, batches, VARIANTS[variant])
    (group,) = experiment.group_map
    if variant == "q_held":
        experiment.optimizers[group].pop("loss_qvalue")
        experiment.target_updaters[group] = None
    shape = experiment.observation_spec[group, "observation"].shape[1:]
    own = ~profile_of(task).neighbours(dict(experiment.task.config), tuple(shape))
    profile = profile_of(task)
    generator = torch.Generator().manual_seed(seed)
    rows: List[Dict[str, float]] = []

    class Diagnosis(Callback):
        def on_batch_collected(self, batch):
            rows.append({"frames": experiment.total_frames, **measure_batch(experiment, batch.detach(), own, generator)})

        def on_evaluation_end(self, rollouts):
            table = episode_table(rollouts, profile.episode_metrics, experiment.task.config)
            row = {f"eval_{k}": v.mean().item() for k, v in table.items()}
            if rows and rows[-1]["frames"] == experiment.total_frames:
                rows[-1].update(row)
            else:
                rows.append({"frames": experiment.total_frames, **row})

    callback = Diagnosis()
    callback.experiment = experiment
    experiment.callbacks = [*experiment.callbacks, callback]
    checkpoint = experiment.algorithm.prerequisites["solo"]
    experiment.run()
    experiment.close()
    return {"variant": variant, "seed": seed, "one_agent_loss_qvalue": one_agent_td(task, seed, checkpoint), "rows": rows}


def plot(results: List[Dict], out: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = ["eval_completion", "eval_collisions", "loss_qvalue", "q_climbed", "actor_grad_norm", "push_neighbours"]
    figure, axes = plt.subplots(2, 3, figsize=(15, 7))
    colours = {v: f"C{i}" for i, v in enumerate(VARIANTS)}
    for result in results:
        for axis, key in zip(axes.flat, panels):
            points = [(r["frames"], r[key]) for r in result["rows"] if key in r]
            axis.plot(*zip(*points), marker="o", markersize=3, color=colours[result["variant"]],
                      label=result["variant"] if result["seed"] == min(x["seed"] for x in results) else None)
            axis.set_title(key.replace("_", " "))
            axis.set_xlabel("multi-agent frames")
        axes.flat[2].axhline(result["one_agent_loss_qvalue"], color="grey", linestyle=":", linewidth=1)
    axes.flat[2].set_yscale("log")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="center right")
    figure.suptitle(title + " (dotted: the solo Q's loss on one-agent transitions)")
    figure.tight_layout(rect=(0, 0, 0.88, 1))
    figure.savefig(out, dpi=100)
    plt.close(figure)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="vmas/navigation")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS)[:5], choices=list(VARIANTS))
    parser.add_argument("--tag", default="", help="output name suffix, so that runs do not overwrite each other")
    parser.add_argument("--batches", type=int, default=4)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = out / (f"isac_diagnosis_{args.task.replace('/', '_')}" + (f"_{args.tag}" if args.tag else ""))
    items = [(v, args.task, s, args.batches) for s in args.seeds for v in args.variants]
    results = []
    with multiprocessing.get_context("spawn").Pool(args.jobs, maxtasksperchild=1) as pool:
        for result in pool.imap_unordered(run, items):
            results.append(result)
            results.sort(key=lambda r: (args.variants.index(r["variant"]), r["seed"]))
            last = [r for r in result["rows"] if "eval_completion" in r]
            print(f"{result['variant']} seed {result['seed']}: completion "
                  + " ".join(f"{r['eval_completion']:.2f}" for r in last), flush=True)
            from benchmarl_mates.atomic_write import write_text_atomically

            write_text_atomically(stem.with_suffix(".json"), json.dumps({"args": vars(args), "results": results}, indent=1))
            plot(results, stem.with_suffix(".png"), f"MATES under ISAC, {args.task}, team 8, mini scale")
    print(f"wrote {stem}.json and .png")


if __name__ == "__main__":
    main()
