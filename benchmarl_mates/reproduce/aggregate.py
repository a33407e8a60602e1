"""A figure's numbers from its finished runs: raw values, the aggregated table (mean, 95%
CI, n) and the PNG, in one folder.

    python -m benchmarl_mates.reproduce.aggregate fig2|fig3|fig4 <runs folder> <figure folder>

- fig2 (task completion during training): the paper's metric of the task at every
  evaluation (the marl-eval json each run writes), x in environment frames *including
  the solo phase*, a dashed line where the solo phase ends; a method that trains
  nothing (Solo, Random policy) is one evaluation drawn across the plot.
- fig3 (team sizes, baselines) and fig4 (team sizes, ablations): each run's
  ``team_sizes.json``.

Episodes of all seeds are pooled: mean and Student-t 95% CI over seeds x episodes (n), as
the paper reports; beside it the IQM with a 95% bootstrap interval stratified by seed
(``benchmarl_mates.intervals``). Cells are (algorithm, task) as in the paper, one subplot
each; a run trained for another number of frames than its scale's
(``experiment.max_n_frames=``) is a cell of its own, named with its budget, as is every
cell of a scale other than ``ci`` and ``mini`` (``scale=long``). A point that fewer seeds
give than its method ran (seeds evaluated at other team sizes) is drawn hollow and listed
under the table and in ``partial_points.txt``.
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

from omegaconf import DictConfig, ListConfig, OmegaConf

from benchmarl_mates.intervals import iqm_ci95, mean_ci95
from benchmarl_mates.compose import compose_config
from benchmarl_mates.plan import given_options, plan_of, read_plan
from benchmarl_mates.prerequisites.record import PREREQUISITES_FILE
from benchmarl_mates.reproduce.job import read_status
from benchmarl_mates.reproduce.lane import COMMITTED_FILE, solo_run_record
from benchmarl_mates.tasks.registry import profile_of

#: Fig. 2's two halves, as the paper's: (a) direct baselines, (b) expert-guided baselines
FIG2_PANELS = {
    "fig2a": ("MATES", "MATES-NH", "Solo", "Solo (N_i visible)", "Classic MARL", "Full fine-tuning"),
    "fig2b": ("MATES", "MATES-NH", "PegMARL", "R2BC"),
}
#: the methods each figure shows (Fig. 2 and 3: MATES and the baselines; Fig. 4: ablations)
FIGURE_METHODS = {
    "fig2": ("MATES", "MATES-NH", "Solo", "Solo (N_i visible)", "Classic MARL", "Full fine-tuning", "PegMARL", "R2BC"),
    "fig3": ("MATES", "MATES-NH", "Solo", "Solo (N_i visible)", "Classic MARL", "Full fine-tuning", "PegMARL", "R2BC"),
    "fig4": ("MATES", "Solo", "Solo (N_i visible)", "Random policy", "Adapter-only", "Frozen random backbone"),
}


#: overrides that place a run in its figure (its cell, method and seed); any other one,
#: e.g. a try of reproduce/tries.sh, names a variant of the method
PLACING = ("scale", "algorithm", "task", "model", "model.adapter_init", "seed")
#: the scales whose budget a cell's name leaves out (the results' first cells); another
#: scale's cells are named with their frames, as a run given experiment.max_n_frames is
UNNAMED_SCALES = ("ci", "mini")
#: the action space a run chose: discrete actions on VMAS name a cell of their own (IQL, VDN, QMIX)
ACTIONS = "experiment.prefer_continuous_actions"
#: overrides of the budget: the frames name the cell; how often it is evaluated names nothing
BUDGET = ("experiment.max_n_frames", "experiment.evaluation_interval")


class Run:
    """A finished run folder: its cell, method label, seed and where its results are."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.status = read_status(folder)
        # a run committed by reproduce/lane.sh carries its experiment's json files and the
        # record of its solo phase (committed.json); a run folder on disk points at them
        self.committed = _read_json(folder / COMMITTED_FILE)
        self.experiment = folder / "experiment" if self.committed else Path(self.status["experiment"])
        given = list(OmegaConf.load(folder / ".hydra" / "overrides.yaml"))
        overrides = dict(o.lstrip("+").split("=", 1) for o in given)
        # what the run composed, also where the config's defaults chose it (IPPO, Navigation)
        hydra = OmegaConf.load(folder / ".hydra" / "hydra.yaml").hydra
        choices = hydra.runtime.choices
        self.algorithm, self.task = choices["algorithm"], choices["task"]
        self.seed = int(overrides.get("seed", 0))
        config = OmegaConf.load(folder / ".hydra" / "config.yaml")
        #: what the run read (its plan.json; a run from before plans were written: its overrides composed again)
        app = OmegaConf.select(hydra, "job.config_name") or ("reproduce" if "scale" in overrides else "config")
        plan = read_plan(folder, choices["model"], self.experiment) or plan_of(compose_config(given, app), check=False)
        self.base_method = plan.label
        self.adapter_start = [overrides["model.adapter_init"]] if "model.adapter_init" in overrides else []
        #: settings beyond the run's cell, budget, method, adapter start and seed that the run read, with the
        #: values it composed (name_differing_settings names a method by those that differ among its runs)
        self.read_settings = {k: _value(config, k, overrides.get(k)) for k in dict.fromkeys(given_options(given))
                              if plan.reads(k) and k not in PLACING + BUDGET + (ACTIONS,)
                              and not k.startswith(("reproduce.", "task.", "hydra."))}
        self.method_named: List[str] = []
        #: each given setting as it was written (a name shows it so; values are compared as composed)
        self.written = overrides
        frames = overrides.get("experiment.max_n_frames")
        if frames is None and overrides.get("scale") not in UNNAMED_SCALES:
            frames = OmegaConf.load(folder / ".hydra" / "config.yaml").experiment.max_n_frames
        self.budget = f", {int(frames):,} frames" if frames else ""
        if str(overrides.get(ACTIONS, "true")).lower() == "false":
            self.budget += ", discrete actions"
        #: the task settings given to it, at the values it composed; those that differ between runs of a cell
        #: name it (finished_runs); a setting given to one run is compared with the value another composed
        self.task_settings = {k: _value(config, k, overrides[k]) for k in sorted(overrides) if k.startswith("task.")}
        self.config = config
        self.settings_named = ""

    @property
    def method(self) -> str:
        variant = [*self.adapter_start, *self.method_named]
        return f"{self.base_method} ({', '.join(variant)})" if variant else self.base_method

    @property
    def is_try(self) -> bool:
        """A try: a setting it read that the other runs of its method in its cell do not share."""
        return bool(self.method_named)

    @property
    def cell(self) -> str:
        return f"{self.algorithm.upper()} {self.task}{self.budget}{self.settings_named}"

    def solo_frames(self) -> int:
        """Frames of the solo phase this run transferred (0 if none)."""
        if self.committed:
            return int((self.committed.get("solo_run") or {}).get("frames", 0))
        return int((solo_run_record(self.experiment) or {}).get("frames", 0))

    def evaluations(self, metric: str) -> List[Tuple[int, List[float]]]:
        """``[(frames of the multi-agent phase, per-episode values)]`` from the marl-eval json."""
        return [(step["step_count"], step[metric]) for step in evaluation_steps(self.experiment) if metric in step]


def _value(config, key: str, given: Optional[str] = None) -> str:
    """``key``'s value as the run composed it (its ``.hydra/config.yaml``), in the words of an
    override; where that record lacks it, the value it was given, else ``default``."""
    value = OmegaConf.select(config, key, default=None, throw_on_missing=False)
    if value is None:
        return "default" if given is None else given
    if isinstance(value, (DictConfig, ListConfig)):
        value = OmegaConf.to_container(value, resolve=True)
    return str(value).lower() if isinstance(value, bool) else str(value)


def _read_json(path: Path, missing: Any = None) -> Dict[str, Any]:
    """The json file ``path`` (``missing`` where absent, ``{}`` by default); an unreadable one
    is named, with the fix."""
    if not path.is_file():
        return {} if missing is None else missing
    try:
        return json.loads(path.read_text())
    except ValueError as error:
        raise ValueError(f"{path} cannot be read ({error}): it was cut or changed by hand; run the run's step "
                         "again (its job skips what is done and redoes this) or restore the file.") from None


def evaluation_steps(experiment: Path) -> List[Dict[str, Any]]:
    """The evaluations in the marl-eval json of a BenchMARL experiment folder
    (``experiment.create_json``), in frame order: ``{step_count, return, <metric>: [...]}``."""
    (log,) = [p for p in experiment.glob("*.json") if p.name != PREREQUISITES_FILE]
    data = _read_json(log)
    (seed_data,) = [s for env in data.values() for task in env.values() for algo in task.values() for s in algo.values()]
    return sorted((v for k, v in seed_data.items() if k.startswith("step_")), key=lambda v: v["step_count"])


def finished_runs(runs: Path, figure: str) -> List[Run]:
    found = []
    for status in sorted(runs.rglob("status.json")):
        folder = status.parent
        state = read_status(folder)
        if not state.get("train_done") or (figure != "fig2" and not state.get("team_sizes_done")):
            continue
        run = Run(folder)
        if run.base_method in FIGURE_METHODS[figure]:
            found.append(run)
    name_differing_settings(found)
    refuse_twins(found)
    return found


def refuse_twins(runs: List[Run]) -> None:
    """Refuses two runs of one method and seed in one cell: they read the same settings (they
    differ only in what neither reads, e.g. a sweep's solo budget given to the Random policy),
    so pooling both would count one run's episodes twice and narrow its interval."""
    by_place: Dict[Tuple[str, str, int], List[Run]] = defaultdict(list)
    for run in runs:
        by_place[(run.cell, run.method, run.seed)].append(run)
    for (cell, method, seed), twins in sorted(by_place.items()):
        if len(twins) > 1:
            folders = ", ".join(str(r.folder) for r in twins)
            raise ValueError(f"{len(twins)} runs of {method}, seed {seed}, in {cell} read the same settings and differ "
                             f"only in settings none of them reads ({folders}): pooled, one run's episodes would count "
                             "twice. Keep one of them in the runs folder (or aggregate them apart).")


def name_differing_settings(runs: List[Run]) -> None:
    """Names each run's cell with the ``task.*`` settings that differ between the runs of its
    cell, compared at the values each run composed (a training team of 3 and one of 5 are two
    cells, never one pooled curve; a team of 3 given and one left at its default 3 are one);
    settings all its runs share name nothing. Then each run's method with the settings it read
    that the runs of its method in its cell do not share: the runs at the most common value
    (in a tie, the value of those not given the setting) name nothing by it, the others are
    tries named with theirs; with no such value every run names its own."""
    cells: Dict[str, List[Run]] = defaultdict(list)
    for run in runs:
        cells[run.cell].append(run)
    for members in cells.values():
        keys = {k for run in members for k in run.task_settings}
        values = {k: {run.task_settings.get(k) or _value(run.config, k) for run in members} for k in keys}
        differing = sorted(k for k in keys if len(values[k]) > 1)
        for run in members:
            run.settings_named = "".join(f", {k}={run.task_settings.get(k) or _value(run.config, k)}"
                                         for k in differing)
    methods: Dict[Tuple[str, str, tuple], List[Run]] = defaultdict(list)
    for run in runs:
        methods[(run.cell, run.base_method, tuple(run.adapter_start))].append(run)
    for members in methods.values():
        for key in dict.fromkeys(k for run in members for k in run.read_settings):
            value = {id(run): run.read_settings.get(key) or _value(run.config, key) for run in members}
            ranked = Counter(value.values()).most_common()
            if len(ranked) == 1:  # every run of the method read the same
                continue
            tied = {v for v, n in ranked if n == ranked[0][1]}
            # the most common value; in a tie, that of the runs left at the default (not given the setting)
            defaults = {value[id(run)] for run in members if key not in run.read_settings} & tied
            common = next(iter(tied)) if len(tied) == 1 else (next(iter(defaults)) if len(defaults) == 1 else None)
            for run in members:
                if value[id(run)] != common:
                    run.method_named.append(f"{key}={run.written.get(key, value[id(run)])}")


def shared_settings(runs: List[Run]) -> List[str]:
    """The table's lines of the settings each method read that all its runs of a cell share
    (so its name leaves them out): ``- <cell> | <method>: key=value, ...``."""
    by_method: Dict[Tuple[str, str], List[Run]] = defaultdict(list)
    for run in runs:
        by_method[(run.cell, run.method)].append(run)
    lines = []
    for (cell, method), members in sorted(by_method.items()):
        keys = dict.fromkeys(k for run in members for k in run.read_settings if all(k in r.read_settings for r in members))
        shared = [f"{k}={members[0].written.get(k, members[0].read_settings[k])}" for k in keys
                  if len({run.read_settings[k] for run in members}) == 1 and f"{k}=" not in method]
        if shared:
            lines.append(f"- {cell} | {method}: {', '.join(shared)}")
    if not lines:
        return []
    return ["", "Settings a method read that all its runs share, so its name leaves them out:", "", *lines]


#: the legend's entry of a point that fewer seeds give than its method ran
HOLLOW = "fewer seeds than the method ran"


def _plot(out: Path, title: str, panels: Dict[Tuple[str, str], Dict[str, List[Tuple[float, float, float]]]],
          xlabel: str, vlines: Dict[str, Optional[int]], flat: Dict[Tuple[str, str], Dict[str, float]],
          headlines: Sequence[str]):
    """One subplot per (metric, cell): rows are metrics (the paper's first), columns
    cells; lines with CI bands, one legend outside the axes. Nothing to show: no file."""
    if not panels and not flat:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metrics = sorted({m for m, _ in panels} | {m for m, _ in flat}, key=lambda m: (m not in headlines, m))
    cells = sorted({c for _, c in panels} | {c for _, c in flat})
    legend_width = 3.5  # inches to the right of the panels, for the one legend
    figure, axes = plt.subplots(len(metrics), len(cells), figsize=(5 * len(cells) + legend_width, 3.4 * len(metrics) + 0.4),
                                squeeze=False)
    # one colour per method in every panel: tab10's ten distinct ones, tab20 (whose neighbours
    # are light and dark shades of one hue) only for more methods than that
    methods = sorted({m for group in (*panels.values(), *flat.values()) for m in group})
    palette = plt.get_cmap("tab10" if len(methods) <= 10 else "tab20")
    colour = {method: palette(i % palette.N) for i, method in enumerate(methods)}
    for row, metric in enumerate(metrics):
        for column, cell in enumerate(cells):
            axis = axes[row][column]
            if not panels.get((metric, cell)) and not flat.get((metric, cell)):
                axis.set_visible(False)  # the metric is not this cell's task's
                continue
            for method, points in sorted(panels.get((metric, cell), {}).items()):
                xs, means, cis, partial = zip(*points)
                axis.plot(xs, means, marker="o", markersize=3, label=method, color=colour[method],
                          markevery=[i for i, p in enumerate(partial) if not p])
                hollow = [(x, m) for x, m, p in zip(xs, means, partial) if p]  # fewer seeds than the method ran
                if hollow:
                    axis.plot(*zip(*hollow), linestyle="none", marker="o", markersize=5, markerfacecolor="white",
                              color=colour[method], label=HOLLOW)
                axis.fill_between(xs, [m - c for m, c in zip(means, cis)], [m + c for m, c in zip(means, cis)],
                                  color=colour[method], alpha=0.2)
            for method, value in sorted(flat.get((metric, cell), {}).items()):
                axis.axhline(value, linestyle=":", label=method, color=colour[method])
            if vlines.get(cell):
                axis.axvline(vlines[cell], linestyle="--", color="grey", label="solo -> multi-agent")
            axis.set_title(cell)
            axis.set_xlabel(xlabel)
            axis.set_ylabel(metric.replace("_", " "))
    # one legend for the figure, outside the axes, so that no curve hides under it
    entries = {}
    for axis in axes.flat:
        for handle, label in zip(*axis.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    if HOLLOW in entries:  # in grey, last: it is no method's
        entries.pop(HOLLOW)
        entries[HOLLOW] = matplotlib.lines.Line2D([], [], linestyle="none", marker="o", markersize=5,
                                                  markerfacecolor="white", color="grey")
    figure.suptitle(title)
    figure.tight_layout(rect=(0, 0, 1 - legend_width / figure.get_figwidth(), 0.94))
    figure.legend(list(entries.values()), list(entries), loc="center right", fontsize=8, frameon=False)
    figure.savefig(out, dpi=110)
    plt.close(figure)


def _split(panels, keep) -> Dict:
    """``panels`` with only the methods for which ``keep(method)`` holds (empty panels dropped)."""
    kept = {key: {m: v for m, v in group.items() if keep(m)} for key, group in panels.items()}
    return {key: group for key, group in kept.items() if group}


def _write_csv(path: Path, header: List[str], rows: List[list]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows(rows)


#: the summary columns of curves.csv, team_sizes.csv and table.md, after the point's x
SUMMARY = ["mean", "ci95", "iqm", "iqm_low", "iqm_high", "seeds", "n"]


def partial_points(pooled: Dict[tuple, Dict[int, Dict[int, List[float]]]], runs: List[Run]) -> List[str]:
    """Each point (``pooled[(cell, method, ...)][x][seed]``) that fewer seeds give than its
    method ran in its cell (seeds evaluated at other team sizes, or a shorter run's
    evaluations): one line, ``cell | method | ... | x: seeds [..] of [..]``. The figures
    draw them hollow, so that a curve of mixed seed sets is not read as one."""
    ran = _seeds_by_method(runs)
    return [f"{' | '.join(map(str, key))} | {x:,}: seeds {sorted(by_seed)} of {sorted(ran[key[:2]])}"
            for key, by_x in sorted(pooled.items()) for x, by_seed in sorted(by_x.items())
            if set(by_seed) != ran[key[:2]]]


def _points(by_x: Dict[int, Dict[int, List[float]]], seeds: set) -> List[Tuple[int, list, bool]]:
    """``[(x, SUMMARY, partial)]`` in x's order; ``partial``: fewer seeds than ``seeds``."""
    return [(x, _summary(by_seed), set(by_seed) != seeds) for x, by_seed in sorted(by_x.items())]


def _seeds_by_method(runs: List[Run]) -> Dict[Tuple[str, str], set]:
    """The seeds each method ran in each cell."""
    seeds: Dict[Tuple[str, str], set] = defaultdict(set)
    for run in runs:
        seeds[(run.cell, run.method)].add(run.seed)
    return seeds


def _summary(by_seed: Dict[int, List[float]]) -> list:
    """One point's ``SUMMARY``: the paper's mean and t-interval over all episodes, the IQM
    with its interval stratified by seed, the number of seeds and of episodes."""
    pooled = [v for values in by_seed.values() for v in values]
    return [*mean_ci95(pooled), *iqm_ci95(list(by_seed.values())), len(by_seed), len(pooled)]


def training_curves(runs: List[Run], out: Path) -> List[list]:
    """Fig. 2: ``raw.csv``, ``curves.csv``, ``table.md`` (last evaluation), ``fig2a.png``
    (direct baselines), ``fig2b.png`` (expert-guided), ``fig2_variants.png`` (tries)."""
    pooled: Dict[Tuple[str, str], Dict[int, Dict[int, List[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list)))
    raw, offsets = [], {}
    for run in runs:
        metric = profile_of(run.task).headline
        offset = run.solo_frames()
        offsets[run.cell] = max(offsets.get(run.cell, 0), offset)
        for frames, values in run.evaluations(metric):
            pooled[(run.cell, run.method)][offset + frames][run.seed] += values
            raw += [[run.cell, run.method, run.seed, offset + frames, metric, v] for v in values]
    _write_csv(out / "raw.csv", ["cell", "method", "seed", "frames", "metric", "value"], raw)
    panels: Dict[Tuple[str, str], Dict[str, list]] = defaultdict(dict)
    flat: Dict[Tuple[str, str], Dict[str, float]] = defaultdict(dict)
    headlines = {r.cell: profile_of(r.task).headline for r in runs}
    rows = []
    seeds = _seeds_by_method(runs)
    for (cell, method), by_frames in sorted(pooled.items()):
        summaries = _points(by_frames, seeds[(cell, method)])
        rows += [[cell, method, headlines[cell], f, *summary] for f, summary, _ in summaries]
        points = [(f, summary[0], summary[1], partial) for f, summary, partial in summaries]
        if len(points) == 1:  # trained nothing: one evaluation
            flat[(headlines[cell], cell)][method] = points[0][1]
        else:
            panels[(headlines[cell], cell)][method] = points
    _write_csv(out / "curves.csv", ["cell", "method", "metric", "frames", *SUMMARY], rows)
    tries = {r.method for r in runs if r.is_try}
    base = {r.method: r.base_method for r in runs}
    xlabel = "environment frames (solo phase included)"
    for name, shown in FIG2_PANELS.items():
        keep = lambda m: m not in tries and base[m] in shown  # noqa: E731
        kind = "direct baselines" if name == "fig2a" else "expert-guided baselines"
        _plot(out / f"{name}.png", f"Task completion during training, {kind} (mean, 95% CI)",
              _split(panels, keep), xlabel, offsets, _split(flat, keep), list(headlines.values()))
    if tries:
        tried = {base[m] for m in tries}
        keep = lambda m: base[m] in tried  # noqa: E731
        _plot(out / "fig2_variants.png", "Tries and variants, during training (mean, 95% CI)",
              _split(panels, keep), xlabel, offsets, _split(flat, keep), list(headlines.values()))
    last = {(row[0], row[1]): row for row in rows}
    return [last[key] for key in sorted(last)], partial_points(pooled, runs)


def team_size_curves(runs: List[Run], out: Path, figure: str) -> List[list]:
    """Fig. 3/4: ``raw.csv``, ``team_sizes.csv``, ``team_sizes_by_seed.csv`` (each seed's
    mean per team size), ``table.md``, ``<figure>.png``; every metric of the task (the
    headline first), one row of subplots each."""
    pooled: Dict[Tuple[str, str, str], Dict[int, Dict[int, List[float]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list)))
    raw = []
    for run in runs:
        results = _read_json(run.folder / "team_sizes.json")
        for size, row in results["metrics"].items():
            for metric, stats in row.items():
                pooled[(run.cell, run.method, metric)][int(size)][run.seed] += stats["values"]
                raw += [[run.cell, run.method, run.seed, int(size), metric, v] for v in stats["values"]]
    _write_csv(out / "raw.csv", ["cell", "method", "seed", "n_agents", "metric", "value"], raw)
    headlines = {r.cell: profile_of(r.task).headline for r in runs}
    panels: Dict[Tuple[str, str], Dict[str, list]] = defaultdict(dict)
    rows, seed_rows = [], []
    seeds = _seeds_by_method(runs)
    order = lambda key: (key[0], key[2] != headlines[key[0]], key[2], key[1])  # noqa: E731
    for (cell, method, metric) in sorted(pooled, key=order):
        by_size = sorted(pooled[(cell, method, metric)].items())
        summaries = _points(pooled[(cell, method, metric)], seeds[(cell, method)])
        panels[(metric, cell)][method] = [(size, summary[0], summary[1], partial) for size, summary, partial in summaries]
        rows += [[cell, method, metric, size, *summary] for size, summary, _ in summaries]
        seed_rows += [[cell, method, metric, size, seed, statistics.fmean(values), len(values)]
                      for size, by_seed in by_size for seed, values in sorted(by_seed.items())]
    _write_csv(out / "team_sizes.csv", ["cell", "method", "metric", "n_agents", *SUMMARY], rows)
    _write_csv(out / "team_sizes_by_seed.csv", ["cell", "method", "metric", "n_agents", "seed", "mean", "n"], seed_rows)
    title = "Team sizes: " + ("baselines" if figure == "fig3" else "ablations") + " (mean, 95% CI)"
    tries = {r.method for r in runs if r.is_try}
    base = {r.method: r.base_method for r in runs}
    _plot(out / f"{figure}.png", title, _split(panels, lambda m: m not in tries), "agents", {}, {},
          list(headlines.values()))
    if tries:
        tried = {base[m] for m in tries}
        _plot(out / f"{figure}_variants.png", "Team sizes: tries and variants (mean, 95% CI)",
              _split(panels, lambda m: base[m] in tried), "agents", {}, {}, list(headlines.values()))
    return rows, partial_points(pooled, runs)


def last_attempt_only(status: Dict) -> bool:
    """Whether a run's recorded training cost is its last attempt's only: resumed after a
    kill under a package before 9bb8d5f, whose records kept no earlier attempt's cost."""
    return bool(status.get("resumed_from")) and "train_attempts" not in status


def run_costs(runs: List[Run], out: Path) -> List[str]:
    """``costs.csv`` (each run's wall and CPU seconds of training and of the team-size
    evaluation, as its ``status.json`` records them; CPU blank where not recorded, training
    blank where the record holds only a resumed run's last attempt) and the table.md lines:
    per cell and method, min / median / max over its runs."""
    fields = [f"{step}_{kind}_s" for step in ("train", "team_sizes") for kind in ("wall", "cpu")]
    unknown = [r for r in runs if last_attempt_only(r.status)]
    rows = [[r.cell, r.method, r.seed, *("" if r in unknown and field.startswith("train_") else r.status.get(field, "")
                                         for field in fields)] for r in runs]
    _write_csv(out / "costs.csv", ["cell", "method", "seed", *fields], rows)
    grouped: Dict[Tuple[str, str], List[list]] = defaultdict(list)
    for row in rows:
        grouped[(row[0], row[1])].append(row[3:])

    def spread(values: List) -> str:
        values = sorted(v / 60 for v in values if v != "")
        return f"{values[0]:.1f} / {statistics.median(values):.1f} / {values[-1]:.1f}" if values else "-"

    lines = ["", "Cost per run in minutes (min / median / max over its runs; a run that trained its solo phase includes it):",
             "", "| cell | method | runs | training, wall | training, CPU | team sizes, wall |", "|---" * 6 + "|"]
    for (cell, method), costs in sorted(grouped.items()):
        train_wall, train_cpu, sizes_wall, _ = zip(*costs)
        lines.append(f"| {cell} | {method} | {len(costs)} | {spread(train_wall)} | {spread(train_cpu)} | {spread(sizes_wall)} |")
    if unknown:
        named = "; ".join(f"{r.method} seed {r.seed}: {r.status.get('iterations_s', 0) / 60:.1f}" for r in unknown)
        lines += ["", f"Training cost not counted for {len(unknown)} run(s) resumed after a kill under a package "
                  "before 9bb8d5f: their record holds only the last attempt's. BenchMARL's iteration time over "
                  f"every attempt, in minutes (without set-up): {named}."]
    return lines


def objective_beside_metric(runs: List[Run], out: Path) -> List[str]:
    """``returns.csv`` and the table.md lines: what the algorithm optimised (BenchMARL's
    episode return, summed over the episode, mean over agents) beside the task's headline
    metric, both from each run's last evaluation during training (the training team size),
    pooled over seeds x episodes as the figures are; ``returns_by_seed.csv`` each seed's mean."""
    pooled: Dict[Tuple[str, str], Dict[str, Dict[int, List[float]]]] = defaultdict(lambda: defaultdict(dict))
    for run in runs:
        steps = evaluation_steps(run.experiment)
        if not steps:
            continue
        headline = profile_of(run.task).headline
        for metric in ("return", headline):
            if metric in steps[-1]:
                pooled[(run.cell, run.method)][metric][run.seed] = list(steps[-1][metric])
    rows = [[cell, method, metric, *_summary(by_seed)]
            for (cell, method), metrics in sorted(pooled.items()) for metric, by_seed in metrics.items()]
    _write_csv(out / "returns.csv", ["cell", "method", "metric", *SUMMARY], rows)
    _write_csv(out / "returns_by_seed.csv", ["cell", "method", "metric", "seed", "mean", "n"],
               [[cell, method, metric, seed, statistics.fmean(values), len(values)]
                for (cell, method), metrics in sorted(pooled.items()) for metric, by_seed in metrics.items()
                for seed, values in sorted(by_seed.items())])
    lines = ["", "What the algorithm optimised beside the task's metric: the episode return (per agent, summed over "
             "the episode) and the headline metric at each run's last evaluation during training (training team size):",
             "", "| cell | method | metric | mean | 95% CI | seeds | n |", "|---" * 7 + "|"]
    lines += [f"| {c} | {m} | {k} | {mean:.3f} | {ci:.3f} | {s} | {n} |" for c, m, k, mean, ci, *_, s, n in rows]
    return lines


def aggregate(figure: str, runs_folder: Path, out: Path) -> Path:
    """Writes the figure folder; returns its ``table.md``."""
    runs = finished_runs(runs_folder, figure)
    if not runs:
        raise FileNotFoundError(f"No finished {figure} runs under {runs_folder}: run reproduce/{figure}.sh first.")
    out.mkdir(parents=True, exist_ok=True)
    if figure == "fig2":
        (rows, partial), x = training_curves(runs, out), "frames (incl. solo)"
    else:
        (rows, partial), x = team_size_curves(runs, out, figure), "agents"
    seeds = sorted({r.seed for r in runs})
    lines = [f"{figure}: {len(runs)} runs, seeds {seeds}, from {runs_folder}",
             "", "mean ± 95% Student-t CI over seeds x episodes (the paper's); IQM [95% bootstrap CI stratified by seed]", "",
             f"| cell | method | metric | {x} | mean | 95% CI | IQM [95% CI] | seeds | n |", "|---" * 9 + "|"]
    lines += [f"| {c} | {m} | {k} | {x:,} | {mean:.3f} | {ci:.3f} | {iqm:.3f} [{low:.3f}, {high:.3f}] | {s} | {n} |"
              for c, m, k, x, mean, ci, iqm, low, high, s, n in rows]
    if partial:
        lines += ["", f"Points from fewer seeds than their method ran (drawn hollow in {figure}'s figures; "
                  "partial_points.txt lists them):", ""]
        lines += [f"- {line}" for line in partial]
    (out / "partial_points.txt").write_text("".join(f"{line}\n" for line in partial))
    lines += shared_settings(runs)
    lines += objective_beside_metric(runs, out)
    lines += run_costs(runs, out)
    table = out / "table.md"
    table.write_text("\n".join(lines) + "\n")
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("figure", choices=sorted(FIGURE_METHODS))
    parser.add_argument("runs", type=Path)
    parser.add_argument("out", type=Path)
    args = parser.parse_args()
    try:
        table = aggregate(args.figure, args.runs, args.out)
    except (ValueError, FileNotFoundError) as error:  # the package's refusals: one line
        raise SystemExit(f"error: {error}") from None
    print(table.read_text())
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
