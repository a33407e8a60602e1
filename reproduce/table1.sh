#!/usr/bin/env bash
# Table I, parameters optimised during multi-agent training, from the networks really
# built (every model-level method, all five cells). Writes reproduce/results/table1.md.
# --scale is accepted for symmetry with fig*.sh: the counts do not depend on it.
set -euo pipefail
while [[ $# -gt 0 ]]; do
  case "$1" in
    --scale) shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
python "$(dirname "$0")/table1.py"
