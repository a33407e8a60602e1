#!/usr/bin/env bash
# One cell at the paper scale on one GPU: Navigation, IPPO, the paper's team of 8,
# BenchMARL's default budget (scale=paper: 3M frames, lr 5e-5, its solo phase included),
# MATES and Classic MARL, sampling, training and the buffer on the device; then prints the
# wall time of each run's steps from its status.json.
#
#   reproduce/gpu_cell.sh [--scale paper|mini|ci] [--device cuda] [--seeds 0] [--out DIR] [override ...]
#
# On a CPU, `--scale ci --device cpu` runs the same script in a minute (the slow test does).
set -euo pipefail
SCALE=paper DEVICE=cuda SEEDS=0 OUT=reproduce/results
EXTRA=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scale) SCALE=$2; shift 2 ;;
    --device) DEVICE=$2; shift 2 ;;
    --seeds) SEEDS=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) EXTRA+=("$1"); shift ;;
  esac
done
case "$SCALE" in ci|mini|paper) ;; *) echo "--scale must be ci, mini or paper, got '$SCALE'" >&2; exit 2 ;; esac
[[ "$SEEDS" =~ ^[0-9]+(,[0-9]+)*$ ]] || { echo "--seeds must be comma-separated whole numbers, got '$SEEDS'" >&2; exit 2; }
THREADS=$(python -c 'import os; print(len(os.sched_getaffinity(0)))')
python -m benchmarl_mates.reproduce.job -m "scale=$SCALE" reproduce.figure=fig2 "reproduce.out=$OUT" \
  "reproduce.threads=$THREADS" algorithm=ippo task=vmas/navigation task.n_agents=8 model=mates,layers/mlp \
  "experiment.sampling_device=$DEVICE" "experiment.train_device=$DEVICE" "experiment.buffer_device=$DEVICE" \
  "${EXTRA[@]}" "seed=$SEEDS"
python - "$OUT/runs/$SCALE" <<'PY'
import json, sys
from pathlib import Path
for status in sorted(Path(sys.argv[1]).rglob("status.json")):
    if "task=vmas/navigation" not in str(status) or "algorithm=ippo" not in str(status):
        continue
    s = json.loads(status.read_text())
    print(f"{status.parent.name}: {s.get('state')}, train {s.get('train_wall_s', float('nan')) / 60:.1f} min")
PY
