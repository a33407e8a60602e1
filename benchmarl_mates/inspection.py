"""What the adapter learned: in held-out situations, what ``C_phi`` does to the frozen solo
policy's input and to its action, as a neighbour comes closer.

    python -m benchmarl_mates.inspection <experiment folder or checkpoint> [--episodes 30]
        [--seed 1000] [--n-agents N] [--out <folder>]

The run's final policy is rebuilt as the team-size evaluation rebuilds it (its overrides,
prerequisite checkpoints and loss state; ``benchmarl_mates.evaluate``), at its training
team size unless ``--n-agents`` says otherwise, and rolled out for one episode in each of
``--episodes`` environments on held-out seeds, deterministic actions. For every agent and
step it compares the observation ``o`` with the adapted observation ``C(o)`` (what the
frozen solo policy reads), the MATES action ``pi_solo(C(o))`` with the solo policy's action
without the adapter ``pi_solo(o)`` (the same frozen network, the adapter bypassed), and
reads the nearest other agent's distance from N_i (the task profile's ``inspection``).

Written to ``<out>`` (default ``<experiment folder>/inspection``): ``inspection.csv`` (per
distance bin: mean, 95% CI and n of ``|C(o) - o|`` per feature group, of the difference
of the two actions, and, where the task has a goal and the actions are continuous, of each
action's component towards it), ``inspection.png``; for image observations (POGEMA) also ``channels.png``, each
channel before and after the adapter in the states with the closest neighbour.
"""
from __future__ import annotations

import argparse
import csv
import math
import tempfile
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl.experiment import Experiment

from benchmarl_mates import arguments
from benchmarl_mates.evaluate import (
    latest_checkpoint, on_device, REFUSALS, rebuilt_run, run_overrides, training_team_size,
)
from benchmarl_mates.intervals import mean_ci95
from benchmarl_mates.models.mates import Mates
from benchmarl_mates.models.roles import role_models
from benchmarl_mates.override_hints import path_override
from benchmarl_mates.tasks.metrics import first_episode
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of

#: distance bins between 0 and the farthest neighbour seen (plus one for none in view)
N_BINS = 6
NONE_IN_VIEW = "none in view"


def rebuild(checkpoint: Path, n_agents: Optional[int] = None, device: Optional[str] = None) -> Experiment:
    """The experiment of ``checkpoint``'s run with that policy loaded (nothing trains), on the
    run's own devices or on ``device``."""
    overrides, config_name = run_overrides(checkpoint.parent.parent)
    overrides = on_device(overrides, device)
    task = next(o.split("=", 1)[1] for o in overrides if o.startswith("task="))
    team_key = profile_of(task).team_key
    # the evaluator's overrides leave the team size out (it sets its own): the training one here
    team = [f"task.{team_key}={n_agents or training_team_size(checkpoint.parent.parent, team_key)}"]
    return rebuilt_run(
        [*overrides, *team, path_override("experiment.save_folder", tempfile.mkdtemp(prefix="mates_inspection_")),
         "experiment.loggers=[]", "experiment.create_json=false"],
        config_name, checkpoint,
    )


def actor_adapter(experiment: Experiment) -> Mates:
    """The MATES model of the experiment's policy; a policy without one is refused."""
    found = [model for _, model in role_models(experiment.policy) if isinstance(model, Mates)]
    if len(found) != 1:
        raise ValueError(
            f"The policy of this run has {len(found)} MATES adapters, so there is no adapter to "
            f"inspect (model: {type(experiment.model_config).__name__}): inspect a run of model=mates "
            "or model=mates_nh."
        )
    return found[0]


@torch.no_grad()
def held_out_states(experiment: Experiment, episodes: int, seed: int) -> torch.Tensor:
    """Observations ``(states, n_agents, *shape)`` of the policy's first episode in each of
    ``episodes`` held-out environments."""
    task = experiment.task
    env = task.get_env_fun(num_envs=episodes, continuous_actions=experiment.continuous_actions, seed=seed,
                           device=experiment.config.sampling_device)()
    try:
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            rollout = env.rollout(experiment.max_steps, experiment.policy, break_when_any_done=False,
                                  auto_cast_to_device=True)
    finally:
        env.close()
    return torch.cat([first_episode(r)["agents", "observation"] for r in rollout.unbind(0)])


@torch.no_grad()
def compare(experiment: Experiment, observations: torch.Tensor) -> Dict[str, torch.Tensor]:
    """Per agent and state ``(states, n_agents)``: the nearest neighbour's distance, the mean
    ``|C(o) - o|`` of each feature group, the actions' difference and their goal components."""
    profile = profile_of(task_name(experiment.task))
    view, config = profile.inspection, experiment.task.config
    model = actor_adapter(experiment)
    adapted = model.adapter(observations)
    shape = tuple(observations.shape[2:])
    out = {"distance": view.neighbour_distance(config, observations)}
    change = (adapted - observations).abs()
    for name, mask in view.groups(config, shape).items():
        out[f"|C(o) - o|, {name}"] = change[..., mask.to(change.device)].mean(-1)

    def action() -> torch.Tensor:
        batch = TensorDict({("agents", "observation"): observations}, batch_size=observations.shape[:1])
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            return experiment.policy(batch)["agents", "action"].float()

    mates = action()
    with model.adapter_disabled():
        solo = action()
    if experiment.continuous_actions:
        out["action difference |a_MATES - a_solo|"] = (mates - solo).norm(dim=-1)
    else:
        out["action changed (share of states)"] = (mates != solo).float()
    if view.goal is not None and not experiment.continuous_actions:
        print("[benchmarl-mates] inspection: discrete actions are indices, not directions, so the goal components "
              "are not drawn; the share of states whose action the adapter changed is", flush=True)
    elif view.goal is not None:
        direction = view.goal(observations)
        direction = direction / direction.norm(dim=-1, keepdim=True).clamp_min(1e-9)
        out["towards the goal, MATES pi_solo(C(o))"] = (mates * direction).sum(-1)
        out["towards the goal, without the adapter pi_solo(o)"] = (solo * direction).sum(-1)
    return out


def distance_bins(distance: torch.Tensor) -> List[Tuple[str, float, float, torch.Tensor]]:
    """``[(label, low, high, mask)]``: equal bins up to the farthest neighbour seen, then none in view."""
    seen = distance[torch.isfinite(distance)]
    bins = []
    if seen.numel():
        top = float(seen.max())
        edges = torch.linspace(0, top, N_BINS + 1).tolist()
        for i, (low, high) in enumerate(zip(edges, edges[1:])):
            upper = distance <= high if i == N_BINS - 1 else distance < high
            bins.append((f"{low:.3g}-{high:.3g}", low, high, (distance >= low) & upper))
    bins.append((NONE_IN_VIEW, math.inf, math.inf, ~torch.isfinite(distance)))
    return bins


def summarise(compared: Dict[str, torch.Tensor]) -> List[Dict[str, object]]:
    """Rows of ``inspection.csv``: every quantity in every distance bin."""
    rows = []
    for label, low, high, mask in distance_bins(compared["distance"]):
        for quantity, values in compared.items():
            if quantity == "distance" or not mask.any():
                continue
            mean, ci = mean_ci95(values[mask].double().cpu().tolist())
            rows.append({"quantity": quantity, "distance_bin": label, "low": low, "high": high,
                         "mean": mean, "ci95": ci, "n": int(mask.sum())})
    return rows


def plot(rows: List[Dict[str, object]], out: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(dict.fromkeys(r["distance_bin"] for r in rows))
    x = {label: i for i, label in enumerate(labels)}
    panels = [("adapted minus raw observation, by feature group", lambda q: q.startswith("|C(o) - o|")),
              ("the action, with and without the adapter", lambda q: not q.startswith("|C(o) - o|"))]
    figure, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    for axis, (name, wanted) in zip(axes, panels):
        for quantity in dict.fromkeys(r["quantity"] for r in rows if wanted(r["quantity"])):
            points = [r for r in rows if r["quantity"] == quantity]
            axis.errorbar([x[r["distance_bin"]] for r in points], [r["mean"] for r in points],
                          yerr=[r["ci95"] for r in points], marker="o", capsize=3, label=quantity)
        axis.set_title(name, fontsize=10)
        axis.legend(fontsize=7)
    counts = {r["distance_bin"]: r["n"] for r in rows}
    axes[2].bar(range(len(labels)), [counts[label] for label in labels], color="0.6")
    axes[2].set_title("agent-steps per bin", fontsize=10)
    for axis in axes:
        axis.set_xticks(range(len(labels)))
        axis.set_xticklabels(labels, rotation=30, fontsize=7)
        axis.set_xlabel("nearest other agent (as N_i shows it)")
    figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(out / "inspection.png", dpi=110)
    plt.close(figure)


@torch.no_grad()
def plot_channels(experiment: Experiment, observations: torch.Tensor, distance: torch.Tensor, out: Path, shown: int = 3) -> None:
    """Image observations: each channel before and after the adapter, closest neighbours first."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    flat = observations.flatten(0, 1)
    order = distance.flatten().argsort()[:shown]
    adapted = actor_adapter(experiment).adapter(observations).flatten(0, 1)
    channels = flat.shape[1]
    figure, axes = plt.subplots(len(order), 2 * channels, figsize=(2.4 * 2 * channels, 2.4 * len(order)), squeeze=False)
    for row, index in enumerate(order.tolist()):
        for c in range(channels):
            for j, (image, label) in enumerate(((flat[index, c], "o"), (adapted[index, c], "C(o)"))):
                axis = axes[row, 2 * c + j]
                shown_image = axis.imshow(image.cpu(), cmap="coolwarm", vmin=-1.5, vmax=1.5)
                axis.set_title(f"{label}, channel {c} (nearest {float(distance.flatten()[index]):.0f})", fontsize=8)
                axis.axis("off")
    figure.colorbar(shown_image, ax=axes, shrink=0.6)
    figure.savefig(out / "channels.png", dpi=110)
    plt.close(figure)


def write(rows: List[Dict[str, object]], out: Path) -> None:
    with open(out / "inspection.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main(argv: Optional[Sequence[str]] = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarl_mates.inspection",
                                     description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("source", type=Path, help="one MATES run's experiment folder or checkpoint")
    parser.add_argument("--episodes", type=arguments.at_least_one, default=30, help="held-out environments, one episode each")
    parser.add_argument("--seed", type=arguments.seed, default=1000, help="held-out seed in [0, 2**32) (training uses others)")
    parser.add_argument("--n-agents", type=arguments.at_least_one, help="team size (default: the training team's)")
    parser.add_argument("--out", type=arguments.output_folder, help="default: <experiment folder>/inspection")
    parser.add_argument("--device", type=arguments.device, help="sampling/train device this machine has (default: the run's)")
    args = parser.parse_args(argv)
    if not args.source.expanduser().exists():
        parser.error(f"argument source: {args.source} does not exist: give a MATES run's experiment folder or checkpoint")
    try:
        checkpoint = latest_checkpoint(args.source.expanduser())
    except (FileNotFoundError, ValueError) as error:
        parser.error(f"argument source: {error}")
    print(f"inspecting {checkpoint}", flush=True)
    try:
        experiment = rebuild(checkpoint, args.n_agents, args.device)
    except REFUSALS as error:
        parser.error(str(error).splitlines()[0])
    if profile_of(task_name(experiment.task)).inspection is None:
        parser.error(f"{task_name(experiment.task)}'s profile has no inspection (TaskProfile.inspection): nothing to read N_i by")
    actor_adapter(experiment)  # refuses a run without one before anything is rolled out
    observations = held_out_states(experiment, args.episodes, args.seed)
    compared = compare(experiment, observations)
    rows = summarise(compared)
    out = args.out or checkpoint.parent.parent / "inspection"
    out.mkdir(parents=True, exist_ok=True)
    write(rows, out)
    plot(rows, out, f"{checkpoint.parent.parent.name}, {checkpoint.stem}: {observations.shape[0]} states x "
                    f"{observations.shape[1]} agents of {args.episodes} held-out episodes")
    if observations.dim() == 5:
        plot_channels(experiment, observations, compared["distance"], out)
    for row in rows:
        print(f"{row['distance_bin']:>14} {row['quantity']:<48} {row['mean']:+.4f} +- {row['ci95']:.4f} (n={row['n']})")
    print(f"written to {out}")
    experiment.close()


if __name__ == "__main__":
    main()
