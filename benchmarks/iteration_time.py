"""MATES vs Classic MARL: training time per iteration, both measured in this one run.

    python benchmarks/iteration_time.py [--algorithm ippo] [--agents 8] [--iters 4]

Navigation with 8 agents and BenchMARL's batch settings (6,000 frames per iteration;
IPPO 10 minibatch passes, ISAC 200 updates of 128 frames);
the first iteration of each run is a warm-up and not counted. Prints the ratio
MATES / Classic for training (BenchMARL's ``timers/training_time`` span: minibatch
updates) and for whole iterations (collection included).
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from benchmarl.experiment import Callback

from benchmarl_mates.compose import compose_config
from benchmarl.hydra_config import load_experiment_from_hydra


class IterationTimer(Callback):
    """Wall time of each iteration's training span and of each whole iteration."""

    def __init__(self):
        super().__init__()
        self.train, self.iteration = [], []
        self._collected = self._iteration_start = None

    def on_batch_collected(self, batch):
        now = time.perf_counter()
        if self._iteration_start is not None:
            self.iteration.append(now - self._iteration_start)
        self._iteration_start = self._collected = now

    def on_train_end(self, training_td, group):
        self.train.append(time.perf_counter() - self._collected)


def measure(model: str, args, folder: str) -> IterationTimer:
    overrides = [
        f"algorithm={args.algorithm}",
        f"model={model}",
        "task=vmas/navigation",
        "experiment=mates",
        f"task.n_agents={args.agents}",
        f"experiment.max_n_iters={args.iters + 1}",
        "experiment.max_n_frames=null",
        f"experiment.on_policy_n_minibatch_iters={args.minibatch_iters}",
        f"experiment.off_policy_n_optimizer_steps={args.optimizer_steps}",
        "experiment.evaluation=False",
        "experiment.checkpoint_at_end=False",
        f"experiment.save_folder={folder}",
        f"seed={args.seed}",
    ]
    if model.startswith("mates"):  # the solo weights do not matter for timing
        overrides += ["+solo.experiment.max_n_frames=6000", "+solo.experiment.max_n_iters=null"]
    cfg = compose_config(overrides)
    timer = IterationTimer()
    experiment = load_experiment_from_hydra(cfg, cfg.hydra.runtime.choices.task, callbacks=[timer])
    experiment.run()
    return timer


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algorithm", default="ippo")
    parser.add_argument("--agents", type=int, default=8)
    parser.add_argument("--iters", type=int, default=4)
    parser.add_argument("--minibatch-iters", type=int, default=10, help="IPPO passes per batch")
    parser.add_argument("--optimizer-steps", type=int, default=200, help="ISAC updates per batch")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    folder = tempfile.mkdtemp(prefix="mates_timing_")
    results = {model: measure(model, args, folder) for model in ("layers/mlp", "mates")}
    rows = {}
    for model, timer in results.items():
        rows[model] = (statistics.mean(timer.train[1:]), statistics.mean(timer.iteration[1:] or timer.iteration))
        print(f"{model:12s} training {rows[model][0]:.3f} s/iter, whole iteration {rows[model][1]:.3f} s/iter")
    classic, mates = rows["layers/mlp"], rows["mates"]
    print(
        f"ratio MATES / Classic MARL ({args.algorithm}, Navigation, {args.agents} agents): "
        f"training {mates[0] / classic[0]:.2f}, whole iteration {mates[1] / classic[1]:.2f}"
    )


if __name__ == "__main__":
    main()
