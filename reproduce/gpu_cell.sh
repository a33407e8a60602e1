#!/usr/bin/env bash
# One cell at the paper scale on one GPU: Navigation, IPPO, the paper's team of 8,
# BenchMARL's default budget (scale=paper: 3M frames, lr 5e-5, its solo phase included),
# MATES and Classic MARL one after the other, sampling, training and the buffer on the
# device; then prints the wall time of each run's training from its status.json.
# Then the mixed case: POGEMA (a numpy environment) sampled on the CPU and trained on the
# device, beside the same run all on the CPU, for exactly $ITERS iterations of the scale's
# batches each (the solo phase likewise: a timing, not a result); prints each run's median
# iteration time (BenchMARL's timers_iteration_time.csv) and their ratio.
#
#   reproduce/gpu_cell.sh [--device cuda] [common.sh options: --scale, --seeds, --out, ...]
#
# On a CPU, `--scale ci --device cpu` runs the same script in minutes (the slow test does).
DEVICE=cuda
ITERS=3
ARGS=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --device) DEVICE=$2; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
source "$(dirname "$0")/common.sh" --scale paper --seeds 0 --jobs 1 "${ARGS[@]}"
rm -f "$OUT/gpu_cell/sweeps/"*.yaml
run_sweep gpu_cell algorithm=ippo task=vmas/navigation "task.n_agents=$TEAM" model=mates,layers/mlp \
  "experiment.sampling_device=$DEVICE" "experiment.train_device=$DEVICE" "experiment.buffer_device=$DEVICE"
python - "$RUNS" <<'PY'
import json, sys
from pathlib import Path
runs = Path(sys.argv[1])
for status in sorted(runs.rglob("status.json")):
    run = str(status.parent.relative_to(runs))
    if "algorithm=ippo" in run and "task=vmas/navigation" in run and "_device=" in run:
        s = json.loads(status.read_text())
        print(f"{run}: {s.get('state')}, train {s.get('train_wall_s', float('nan')) / 60:.1f} min")
PY
TRAINED_ON="$DEVICE,cpu"
[[ "$DEVICE" == cpu ]] && TRAINED_ON=cpu  # on a CPU the two runs are one
run_sweep gpu_cell algorithm=ippo task=pogema/lifelong model=mates experiment.max_n_frames=null \
  "experiment.max_n_iters=$ITERS" ++solo.experiment.max_n_frames=null "++solo.experiment.max_n_iters=$ITERS" \
  experiment.sampling_device=cpu "experiment.train_device=$TRAINED_ON"
python - "$RUNS" <<'PY'
import csv, json, statistics, sys
from pathlib import Path
runs = Path(sys.argv[1])
medians = {}
for status in sorted(runs.rglob("status.json")):
    run = str(status.parent.relative_to(runs))
    if "task=pogema/lifelong" not in run or "sampling_device=cpu" not in run:
        continue
    timers = list(Path(json.loads(status.read_text()).get("experiment", "/none")).rglob("timers_iteration_time.csv"))
    times = [float(row[1]) for row in csv.reader(timers[0].open())] if timers else []
    train = run.split("train_device=")[1].split(",")[0]
    medians[train] = statistics.median(times) if times else float("nan")
    print(f"{run}: sampled on cpu, trained on {train}: median iteration {medians[train]:.1f} s over {len(times)}")
if len(medians) == 2 and "cpu" in medians:
    (other,) = [d for d in medians if d != "cpu"]
    print(f"iteration time, trained on {other} / on cpu: {medians[other] / medians['cpu']:.2f}")
PY
