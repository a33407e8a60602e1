"""The smallest solo budget whose policy is competent enough to transfer, chosen by measurement.

    python -m benchmarl_mates.reproduce.solo_budget <runs folder> --base "<overrides>" \
        --budgets 240000 480000 ... [--write DIR] [--plan]

Each budget is one Solo run (``model=solo solo.experiment.max_n_frames=<budget>``, seed 0,
``solo.select=best_headline``) evaluated at team sizes that include 1 and ``--team``; the
Random policy's run (``model=random``) is evaluated at the same sizes. A budget is
*competent* when its solo policy, alone (1 agent), reaches at least ``--ratio`` times the
Random policy's headline metric there, and at ``--team`` agents its 95% interval lies wholly
above Random's (lower bound above Random's upper bound; the reverse where the headline is
lower-is-better). The chosen budget is the smallest competent one; budgets are tried in
increasing order, and none past the first competent one is trained. If none is competent,
the methods run at the closest (the table says so). The table names the checkpoint each
budget's selection kept: a selection by best evaluation can keep the same early one at
every budget.

``--write DIR`` writes ``solo_budget.{csv,md}``: one row per evaluated budget (and Random),
the headline at 1, ``--team`` and 16 agents with its interval, the criterion's two tests,
and the decision. ``--plan`` prints the runs the lane must have next, one line of overrides
each: the Random run, the budgets up to the first competent one or the first not yet
evaluated, then, once a budget is chosen, ``--then`` for every method x seed at that budget.
"""
from __future__ import annotations

import argparse
import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from benchmarl_mates.reproduce.job import read_status
from benchmarl_mates.reproduce.lane import COMMITTED_FILE, find_run, finished, solo_run_record
from benchmarl_mates.tasks.registry import profile_of

BUDGET_KEY = "solo.experiment.max_n_frames"
RANDOM_RUN = ("model=random", "seed=0")


def solo_run(budget: int) -> List[str]:
    """The overrides of one budget's Solo run (besides the base)."""
    return ["model=solo", "solo.select=best_headline", f"{BUDGET_KEY}={budget}", "seed=0"]


@dataclass
class Point:
    """The headline's mean and 95% half-width at one team size."""
    mean: float
    ci95: float


@dataclass
class Verdict:
    """One evaluated budget against the Random policy; ``kept``: the frames of the solo
    checkpoint its selection kept, and that evaluation's headline during training."""
    budget: int
    points: Dict[int, Point]
    ratio_alone: float
    apart_in_team: bool
    competent: bool
    kept: Optional[tuple] = None


def kept_checkpoint(run: Path) -> Optional[tuple]:
    """``(frames, headline during training)`` of the solo checkpoint a run transferred, from
    its lane copy's record or its experiment's (``None``: kept the last, or no record)."""
    copied = run / COMMITTED_FILE
    record = (json.loads(copied.read_text()).get("solo_run") if copied.is_file()
              else solo_run_record(Path(read_status(run)["experiment"])))
    selected = (record or {}).get("selected")
    return (selected["frames"], selected.get("headline_value")) if selected else None


def headline_points(run: Path, headline: str) -> Dict[int, Point]:
    """``{team size: Point}`` of a finished run's ``team_sizes.json``."""
    path = run / "team_sizes.json"
    try:
        metrics = json.loads(path.read_text())["metrics"]
        return {int(size): Point(row[headline]["mean"], row[headline]["ci95"]) for size, row in metrics.items()}
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{path} cannot be read as a team-size evaluation of '{headline}' "
                         f"({type(error).__name__}: {error}): copy the run again, or delete it to run it again") from None


def judge(budget: int, solo: Dict[int, Point], random: Dict[int, Point], team: int, ratio: float,
          lower_is_better: bool) -> Verdict:
    """Whether ``solo`` passes the criterion of the module's docstring against ``random``."""
    for size in (1, team):
        if size not in solo or size not in random:
            raise ValueError(f"the budget {budget:,}'s Solo run or the Random run has no evaluation at {size} "
                             f"agent(s): evaluate both with reproduce.team_sizes including 1 and {team}")
    alone, rand_alone = solo[1].mean, random[1].mean
    if lower_is_better:
        ratio_alone = rand_alone / alone if alone > 0 else float("inf")
        apart = solo[team].mean + solo[team].ci95 < random[team].mean - random[team].ci95
    else:
        ratio_alone = alone / rand_alone if rand_alone > 0 else float("inf")
        apart = solo[team].mean - solo[team].ci95 > random[team].mean + random[team].ci95
    return Verdict(budget, solo, ratio_alone, apart, ratio_alone >= ratio and apart)


def verdicts(runs: Path, base: Sequence[str], budgets: Sequence[int], team: int, ratio: float
             ) -> tuple[Optional[Dict[int, Point]], List[Verdict], List[int]]:
    """The Random run's points (``None``: not finished), the verdicts of the budgets evaluated
    in order up to the first competent one, and the budgets still to run (the next one first)."""
    task = next(o.split("=", 1)[1] for o in base if o.startswith("task="))
    profile = profile_of(task)
    lower = profile.headline in profile.lower_is_better
    random_run = find_run(runs, [*base, *RANDOM_RUN]) if runs.is_dir() else None
    random = headline_points(random_run, profile.headline) if random_run and finished(random_run) else None
    judged: List[Verdict] = []
    for index, budget in enumerate(sorted(budgets)):
        run = find_run(runs, [*base, *solo_run(budget)]) if runs.is_dir() else None
        if random is None or run is None or not finished(run):
            return random, judged, sorted(budgets)[index:]
        judged.append(judge(budget, headline_points(run, profile.headline), random, team, ratio, lower))
        judged[-1].kept = kept_checkpoint(run)
        if judged[-1].competent:
            return random, judged, []
    return random, judged, []


def chosen(judged: Sequence[Verdict], pending: Sequence[int]) -> Optional[int]:
    """The smallest competent budget; once every budget is judged and none is, the closest
    (the highest ratio alone, then apart in the team, then the smallest); ``None``: not yet."""
    competent = next((v.budget for v in judged if v.competent), None)
    if competent is not None or pending or not judged:
        return competent
    return max(judged, key=lambda v: (v.ratio_alone, v.apart_in_team, -v.budget)).budget


def write_table(folder: Path, random: Optional[Dict[int, Point]], judged: Sequence[Verdict], pending: Sequence[int],
                team: int, ratio: float) -> None:
    """``solo_budget.csv`` and ``solo_budget.md`` in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    sizes = sorted({1, team, 16})
    rows = [("Random policy", "", random, "", "", "")] if random else []
    rows += [(f"Solo, {v.budget:,} frames", _kept(v.kept), v.points, f"{v.ratio_alone:.2f}",
              "yes" if v.apart_in_team else "no", "competent" if v.competent else "not competent") for v in judged]
    header = ["policy", "checkpoint kept (its headline in training)", *[f"{s} agent(s)" for s in sizes],
              f"x Random alone (>= {ratio:g})", f"interval above Random's at {team}", "verdict"]
    def cell(points, size):
        return f"{points[size].mean:.2f} ± {points[size].ci95:.2f}" if size in points else ""

    table = [[name, k, *[cell(points, s) for s in sizes], r, a, v] for name, k, points, r, a, v in rows]
    with open(folder / "solo_budget.csv", "w", newline="") as f:
        csv.writer(f).writerows([header, *table])
    decision = chosen(judged, pending)
    if decision is not None and any(v.competent for v in judged):
        closing = f"Chosen: **{decision:,} frames**, the smallest competent budget."
    elif decision is not None:
        closing = (f"No budget tried is competent; the cell runs at the closest, **{decision:,} frames** "
                   "(the highest ratio alone, then the smallest budget).")
    elif pending:
        closing = f"Not decided yet: {pending[0]:,} frames is the next budget to evaluate."
    else:
        closing = "Nothing evaluated yet."
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header), *["| " + " | ".join(r) + " |" for r in table],
             "", closing, ""]
    (folder / "solo_budget.md").write_text("\n".join(lines))


def _kept(kept: Optional[tuple]) -> str:
    if kept is None:
        return "the last"
    frames, headline = kept
    return f"{frames:,} frames" + ("" if headline is None else f" ({headline:.2f})")


def plan(base: Sequence[str], random: Optional[Dict[int, Point]], judged: Sequence[Verdict], pending: Sequence[int],
         then: Sequence[str], seeds: Sequence[int]) -> List[str]:
    """The override lines the lane needs now (see the module)."""
    lines = [" ".join([*base, *RANDOM_RUN])]
    lines += [" ".join([*base, *solo_run(v.budget)]) for v in judged]
    if pending:
        lines.append(" ".join([*base, *solo_run(pending[0])]))
    decision = chosen(judged, pending)
    if decision is not None:
        at_budget = ["solo.select=best_headline", f"{BUDGET_KEY}={decision}"]
        lines += [" ".join([*base, *at_budget, f"model={model}", f"seed={seed}"]) for model in then for seed in seeds]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, help="the folder holding the runs (or their lane copies)")
    parser.add_argument("--base", required=True, help="the overrides every run shares (scale, algorithm, task...)")
    parser.add_argument("--budgets", type=int, nargs="+", required=True, help="solo budgets in frames")
    parser.add_argument("--team", type=int, default=8, help="the training team (default 8)")
    parser.add_argument("--ratio", type=float, default=2.0, help="Solo alone over Random alone (default 2)")
    parser.add_argument("--write", type=Path, help="write solo_budget.{csv,md} into this folder")
    parser.add_argument("--plan", action="store_true", help="print the runs the lane needs now")
    parser.add_argument("--then", nargs="*", default=[], help="--plan: the methods (model=) run at the chosen budget")
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2], help="--plan: their seeds")
    args = parser.parse_args()
    for name, ok in (("--budgets", all(b >= 1 for b in args.budgets)), ("--team", args.team >= 1),
                     ("--ratio", args.ratio > 0)):
        if not ok:
            parser.error(f"{name} must be {'> 0' if name == '--ratio' else 'whole numbers >= 1'}")
    base = args.base.split()
    if not any(o.startswith("task=") for o in base):
        parser.error("--base names no task=: give the cell's task, e.g. task=vmas/discovery_lidar")
    if args.runs.exists() and not args.runs.is_dir():  # a folder not made yet: the lane's first start
        parser.error(f"{args.runs} is a file: give the folder of the runs (or their lane copies)")
    if args.write and args.write.exists() and not args.write.is_dir():
        parser.error(f"--write {args.write} is a file: give a folder for solo_budget.csv and .md")
    try:
        random, judged, pending = verdicts(args.runs, base, args.budgets, args.team, args.ratio)
    except ValueError as error:  # an unknown task, or a run record that cannot be read
        parser.error(str(error))
    if args.write:
        write_table(args.write, random, judged, pending, args.team, args.ratio)
    if args.plan:
        print("\n".join(plan(base, random, judged, pending, args.then, args.seeds)))
    else:
        print((args.write / "solo_budget.md").read_text() if args.write else
              f"chosen: {chosen(judged, pending)}; pending: {list(pending)}")


if __name__ == "__main__":
    main()
