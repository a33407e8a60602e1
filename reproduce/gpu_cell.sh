#!/usr/bin/env bash
# One cell at the paper scale on one GPU: Navigation, IPPO, the paper's team of 8,
# BenchMARL's default budget (scale=paper: 3M frames, lr 5e-5, its solo phase included),
# MATES and Classic MARL one after the other, sampling, training and the buffer on the
# device; then prints the wall time of each run's training from its status.json.
#
#   reproduce/gpu_cell.sh [--device cuda] [common.sh options: --scale, --seeds, --out, ...]
#
# On a CPU, `--scale ci --device cpu` runs the same script in minutes (the slow test does).
DEVICE=cuda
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
