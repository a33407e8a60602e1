"""MATES vs Classic MARL: time per training iteration, both measured in this run, with the
profile split (forward, backward, optimizer, collection) and the forward-only passes.

    python benchmarks/iteration_time.py [--cell all|ippo-navigation|isac-navigation|ippo-pogema]
        [--repeats 3] [--iters 3] [--threads N] [--paired]

Classic MARL is BenchMARL's own network as a user runs it (``model=layers/mlp``; POGEMA
``model=layers/pogema_resnet``), MATES is ``model=mates``; both get the same experiment
settings. The cells (BenchMARL's batch settings, fewer updates per batch to keep it short):

- ``ippo-navigation``: VMAS Navigation, 8 agents, 6,000 frames per iteration, 10 passes of
  400-frame minibatches (BenchMARL: 45 passes).
- ``isac-navigation``: the same task, 200 updates of 128 frames per iteration (BenchMARL: 1,000).
- ``ippo-pogema``: POGEMA lifelong, 8 agents on 16 x 16 maps, 600 frames per iteration,
  2 passes of 200-frame minibatches (a ResNet pass over 6,400 observations takes about 3 s
  on 2 cores, so BenchMARL's batches would take minutes per iteration).

Each repeat runs Classic and MATES, each in a fresh process and in turn first (so that
neither process state nor a drift of machine speed favours one), for ``iters + 1`` iterations (the first is a warm-up, not counted) through
BenchMARL's own loop and takes, per model, the median of BenchMARL's training span
(``timers/training_time``: value pass, buffer, minibatch updates) and of whole iterations.
Then, on the built experiment, it times ``--updates`` minibatch updates split into loss
forward, backward and optimizer (gradient clipping, step, zero_grad, target update), and
the forward-only passes: the policy at collection size, and IPPO's value pass over the
collected batch (GAE) or ISAC's loss forward without gradients (its target and next-action
passes included); for MATES also the time spent inside its adapters during those passes
(forward hooks, in separate calls), so that what the passes cost beyond the adapter's own
arithmetic, ``(MATES - adapter) / Classic``, is printed too. Last, the frozen-backbone floor: Classic's network with every parameter
frozen and the observation requiring a gradient, so that the backward computes input
gradients only and nothing is stepped (MATES minus its adapter); the training span it
implies is Classic's, with each update's time replaced by the floor's, and MATES' gap to
it is split into the updates' forward (the adapters' share timed by hooks), backward and
optimizer, and the rest of the span. Ratios are
MATES / Classic in the same repeat; the summary gives
min / median / max over the repeats. Torch's (and OpenMP's) threads are set to
``--threads``, by default the cores this process may use. ``--paired`` runs the two
processes of a repeat at the same time instead, each with half the cores: a drift of the
machine's speed (measured here: one side's collection, the same work on both, ranged
0.71-1.26 of the other's between repeats) then slows both sides alike.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Dict, List

import torch
from benchmarl.experiment import Callback
from benchmarl.hydra_config import load_experiment_from_hydra
from tensordict import TensorDictBase

from benchmarl_mates.compose import compose_config
from benchmarl_mates.models.adapter import ConvObservationAdapter, ObservationAdapter

CELLS = {
    "ippo-navigation": dict(
        classic="layers/mlp",
        overrides=["algorithm=ippo", "task=vmas/navigation", "task.n_agents=8",
                   "experiment.on_policy_n_minibatch_iters=10"],
    ),
    "isac-navigation": dict(
        classic="layers/mlp",
        overrides=["algorithm=isac", "task=vmas/navigation", "task.n_agents=8",
                   "experiment.off_policy_n_optimizer_steps=200"],
    ),
    "ippo-pogema": dict(
        classic="layers/pogema_resnet",
        overrides=["algorithm=ippo", "task=pogema/lifelong", "task.num_agents=8", "task.size=16",
                   "experiment.on_policy_collected_frames_per_batch=600",
                   "experiment.on_policy_minibatch_size=200",
                   "experiment.on_policy_n_minibatch_iters=2"],
    ),
}
PARTS = ("training", "iteration", "collection", "forward", "backward", "optimizer",
         "policy_forward_only", "value_forward_only")


class IterationTimer(Callback):
    """Wall time of each iteration's training span and of each whole iteration; keeps the
    last collected batch."""

    def __init__(self):
        super().__init__()
        self.train, self.iteration = [], []
        self._collected = self._iteration_start = None
        self.batch = None

    def on_batch_collected(self, batch):
        now = time.perf_counter()
        if self._iteration_start is not None:
            self.iteration.append(now - self._iteration_start)
        self._iteration_start = self._collected = now
        self.batch = batch  # no copy inside the timed span: the loop does not write to it

    def on_train_end(self, training_td, group):
        self.train.append(time.perf_counter() - self._collected)


def median_seconds(fn: Callable[[], None], n: int) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def update_split(experiment, group: str, n: int) -> Dict[str, float]:
    """Median seconds of one minibatch update's loss forward, backward and optimizer part:
    the calls of BenchMARL's ``Experiment._optimizer_loop``, timed one by one."""
    loss, optimizers = experiment.losses[group], experiment.optimizers[group]
    buffer, updater = experiment.replay_buffers[group], experiment.target_updaters[group]
    split = {"forward": [], "backward": [], "optimizer": []}
    for i in range(n + 3):  # 3 warm-up updates
        batch = buffer.sample().to(experiment.config.train_device)
        start = time.perf_counter()
        values = experiment.algorithm.process_loss_vals(group, loss(batch))
        forward = time.perf_counter() - start
        backward = optimizer = 0.0
        for name, value in values.items():
            if name in optimizers:
                start = time.perf_counter()
                value.backward()
                middle = time.perf_counter()
                experiment._grad_clip(optimizers[name])
                optimizers[name].step()
                optimizers[name].zero_grad()
                backward, optimizer = backward + middle - start, optimizer + time.perf_counter() - middle
        if updater is not None:
            start = time.perf_counter()
            updater.step()
            optimizer += time.perf_counter() - start
        if i >= 3:
            for part, value in zip(split, (forward, backward, optimizer)):
                split[part].append(value)
    row = {part: statistics.median(values) for part, values in split.items()}
    row["forward_adapter"] = adapter_seconds(
        loss_networks(loss), lambda: loss(buffer.sample().to(experiment.config.train_device)), n)
    return row


def frozen_floor(experiment, group: str, n: int) -> Dict[str, float]:
    """The frozen-backbone floor, on the Classic experiment: every parameter frozen, the
    observation requiring a gradient, so the backward computes input gradients only (what
    MATES needs to reach its adapter) and nothing is stepped. Median seconds of the loss
    forward and of that backward. Leaves the experiment's parameters frozen."""
    loss, buffer = experiment.losses[group], experiment.replay_buffers[group]
    for param in loss.parameters():
        param.requires_grad_(False)
    split = {"floor_forward": [], "floor_backward": []}
    for i in range(n + 3):
        batch = buffer.sample().to(experiment.config.train_device)
        for key in experiment.policy.in_keys:
            batch.set(key, batch.get(key).clone().requires_grad_(True))
        start = time.perf_counter()
        values = experiment.algorithm.process_loss_vals(group, loss(batch))
        middle = time.perf_counter()
        torch.autograd.backward([v for v in values.values() if v.requires_grad])
        if i >= 3:
            split["floor_forward"].append(middle - start)
            split["floor_backward"].append(time.perf_counter() - middle)
    return {part: statistics.median(values) for part, values in split.items()}


def updates_per_iteration(experiment) -> int:
    """Minibatch updates in one iteration, as BenchMARL's loop counts them."""
    config, on_policy = experiment.config, experiment.on_policy
    minibatches = -(-config.train_batch_size(on_policy) // config.train_minibatch_size(on_policy))
    return config.n_optimizer_steps(on_policy) * minibatches


def adapter_seconds(modules: List[torch.nn.Module], fn: Callable[[], None], n: int) -> float:
    """Median seconds per call of ``fn`` spent inside the MATES adapters of ``modules`` (0
    when they have none), timed by forward hooks around each adapter call."""
    found = {id(m): m for module in modules for m in module.modules()
             if isinstance(m, (ObservationAdapter, ConvObservationAdapter))}
    adapters = list(found.values())
    if not adapters:
        return 0.0
    spent, started = [0.0], {}

    def before(adapter, args):
        started[id(adapter)] = time.perf_counter()

    def after(adapter, args, output):
        spent[0] += time.perf_counter() - started[id(adapter)]

    hooks = [h for a in adapters for h in (a.register_forward_pre_hook(before), a.register_forward_hook(after))]
    per_call = []
    try:
        for _ in range(n):
            spent[0] = 0.0
            fn()
            per_call.append(spent[0])
    finally:
        for hook in hooks:
            hook.remove()
    return statistics.median(per_call)


def loss_networks(loss) -> List[torch.nn.Module]:
    """The networks a TorchRL loss runs (it keeps them outside its registered submodules)."""
    return [getattr(loss, name) for name in ("actor_network", "critic_network", "qvalue_network") if hasattr(loss, name)]


@torch.no_grad()
def forward_only(experiment, group: str, collected: TensorDictBase, n: int) -> Dict[str, float]:
    """Median seconds of the policy at collection size (one step of every env) and of the
    value pass: IPPO's GAE over the collected batch, or ISAC's loss without gradients; and
    of the adapters' share of each (:func:`adapter_seconds`)."""
    policy_in = collected[:, 0].select(*experiment.policy.in_keys)  # (n_envs, T) -> step 0
    loss = experiment.losses[group]
    sample = None if experiment.on_policy else experiment.replay_buffers[group].sample()
    value_n = max(n // 10, 3) if experiment.on_policy else n

    def policy_pass():
        experiment.policy(policy_in.clone(False))

    def value_pass():
        if experiment.on_policy:
            experiment.algorithm.process_batch(group, collected.clone())
        else:
            loss(sample.clone(False))

    return {
        "policy_forward_only": median_seconds(policy_pass, 10 * n),
        "value_forward_only": median_seconds(value_pass, value_n),
        "policy_adapter": adapter_seconds([experiment.policy], policy_pass, 10 * n),
        "value_adapter": adapter_seconds(loss_networks(loss), value_pass, value_n),
    }


def measure(cell: str, model: str, args, folder: str) -> Dict[str, float]:
    torch.set_num_threads(args.threads)
    overrides = CELLS[cell]["overrides"] + [
        f"model={model}",
        "experiment=mates",
        f"experiment.max_n_iters={args.iters + 1}",
        "experiment.max_n_frames=null",
        "experiment.evaluation=False",
        "experiment.checkpoint_at_end=False",
        "experiment.loggers=[]",
        f"experiment.save_folder={folder}",
        f"seed={args.seed}",
    ]
    if model.startswith("mates"):  # the solo weights do not matter for timing
        overrides += ["+solo.experiment.max_n_frames=6000", "+solo.experiment.max_n_iters=null"]
    timer = IterationTimer()
    cfg = compose_config(overrides)
    experiment = load_experiment_from_hydra(cfg, cfg.hydra.runtime.choices.task, callbacks=[timer])
    experiment.run()
    group = next(iter(experiment.group_map))
    train, iteration = statistics.median(timer.train[1:]), statistics.median(timer.iteration[1:] or timer.iteration)
    row = {
        "training": train,
        "iteration": iteration,
        "collection": iteration - train,
        **update_split(experiment, group, args.updates),
        **forward_only(experiment, group, timer.batch, args.updates),
    }
    row["updates"] = updates_per_iteration(experiment)
    if not model.startswith("mates"):  # last: it freezes the experiment's parameters
        row.update(frozen_floor(experiment, group, args.updates))
        update = row["forward"] + row["backward"] + row["optimizer"]
        floor = row["floor_forward"] + row["floor_backward"]
        row["floor_training"] = train - row["updates"] * (update - floor)
    return row


def side_by_side(cell: str, models: Dict[str, str], args, folder: str) -> Dict[str, Dict[str, float]]:
    """``measure`` of each ``{side: model}`` in its own new process, all at once."""
    with ProcessPoolExecutor(max_workers=len(models), mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {side: pool.submit(measure, cell, model, args, folder) for side, model in models.items()}
        return {side: future.result() for side, future in futures.items()}


def in_fresh_process(cell: str, model: str, args, folder: str) -> Dict[str, float]:
    """``measure`` in a new process: in one process, the second experiment's large tensor
    ops ran about 3x slower than the first's, whichever model came first (allocator state)."""
    return side_by_side(cell, {model: model}, args, folder)[model]


def report(cell: str, rows: List[Dict[str, Dict[str, float]]], classic: str) -> None:
    print(f"\n== {cell}: MATES / Classic MARL ({classic}), {len(rows)} repeats ==")
    print(f"{'part':22s} {'classic (median)':>17s} {'mates (median)':>15s}   ratio min / median / max")
    for part in PARTS:
        c = statistics.median(r["classic"][part] for r in rows)
        m = statistics.median(r["mates"][part] for r in rows)
        ratios = [r["mates"][part] / r["classic"][part] for r in rows]
        unit, scale = ("s", 1) if part in ("training", "iteration", "collection") else ("ms", 1000)
        print(
            f"{part:22s} {c * scale:15.2f}{unit:>2s} {m * scale:13.2f}{unit:>2s}   "
            f"{min(ratios):.2f} / {statistics.median(ratios):.2f} / {max(ratios):.2f}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", default="all", choices=["all", *CELLS])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--iters", type=int, default=3, help="timed iterations per run")
    parser.add_argument("--updates", type=int, default=30, help="minibatch updates in the split")
    parser.add_argument("--threads", type=int, default=None,
                        help="per measurement; default: the cores this process may use (--paired: half)")
    parser.add_argument("--paired", action="store_true", help="run Classic and MATES of a repeat at the same time")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0))
    args.threads = args.threads or (max(1, cores // 2) if args.paired else cores)
    torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}")
    folder = tempfile.mkdtemp(prefix="mates_timing_")
    for cell in CELLS if args.cell == "all" else [args.cell]:
        classic = CELLS[cell]["classic"]
        rows = []
        for repeat in range(args.repeats):
            if args.paired:
                rows.append(side_by_side(cell, {"classic": classic, "mates": "mates"}, args, folder))
            else:
                order = ("classic", "mates") if repeat % 2 == 0 else ("mates", "classic")  # no drift bias
                rows.append({side: in_fresh_process(cell, classic if side == "classic" else "mates", args, folder)
                             for side in order})
            print(
                f"{cell} repeat {repeat}: training ratio "
                f"{rows[-1]['mates']['training'] / rows[-1]['classic']['training']:.2f}, whole iteration "
                f"{rows[-1]['mates']['iteration'] / rows[-1]['classic']['iteration']:.2f}"
            )
        report(cell, rows, classic)
        for name in ("policy", "value"):
            beyond = [(r["mates"][f"{name}_forward_only"] - r["mates"][f"{name}_adapter"])
                      / r["classic"][f"{name}_forward_only"] for r in rows]
            print(
                f"{name} pass, no grad: MATES' adapters took "
                f"{statistics.median(r['mates'][f'{name}_adapter'] for r in rows) * 1000:.2f} ms of it; "
                f"(MATES - adapter) / Classic {min(beyond):.2f} / {statistics.median(beyond):.2f} / {max(beyond):.2f}"
            )
        floor = [r["classic"]["floor_training"] / r["classic"]["training"] for r in rows]
        print(
            f"frozen-backbone floor of the training span (Classic's network frozen, input "
            f"gradients only, no optimizer; adapter cost not included) / Classic: "
            f"{min(floor):.2f} / {statistics.median(floor):.2f} / {max(floor):.2f}; update "
            f"forward {statistics.median(r['classic']['floor_forward'] for r in rows) * 1000:.2f} ms, "
            f"backward {statistics.median(r['classic']['floor_backward'] for r in rows) * 1000:.2f} ms"
        )
        gap_to_floor(rows)


def gap_to_floor(rows: List[Dict[str, Dict[str, float]]]) -> None:
    """What MATES' training span costs beyond the floor, in units of Classic's span, split
    into the updates' forward (and the adapters' share of it), backward and optimizer, and
    the rest of the span (the value pass, the buffer)."""
    def share(row, seconds):  # per-update seconds -> fraction of Classic's training span
        return row["classic"]["updates"] * seconds / row["classic"]["training"]

    parts = {
        "training span": [(r["mates"]["training"] - r["classic"]["floor_training"]) / r["classic"]["training"] for r in rows],
        "update forward": [share(r, r["mates"]["forward"] - r["classic"]["floor_forward"]) for r in rows],
        "of which adapters": [share(r, r["mates"]["forward_adapter"]) for r in rows],
        "update backward": [share(r, r["mates"]["backward"] - r["classic"]["floor_backward"]) for r in rows],
        "optimizer": [share(r, r["mates"]["optimizer"]) for r in rows],
    }
    parts["rest (value pass...)"] = [  # what the updates do not explain
        span - forward - backward - optimizer for span, forward, backward, optimizer in zip(
            parts["training span"], parts["update forward"], parts["update backward"], parts["optimizer"])
    ]
    print("gap of MATES to the floor, as a share of Classic's training span (min / median / max):")
    for part, values in parts.items():
        print(f"  {part:20s} {min(values):+.3f} / {statistics.median(values):+.3f} / {max(values):+.3f}")


if __name__ == "__main__":
    main()
