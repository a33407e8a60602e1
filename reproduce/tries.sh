#!/usr/bin/env bash
# The learning tries: MATES (identity adapter) with one change each,
# trained at the mini scale and evaluated at the team sizes as fig3.sh does, into Fig. 3's
# table beside the methods it is compared with (run fig3.sh with the same --out and cache,
# before or after; finished runs are reused):
#   - an entropy bonus of 0.01 in the multi-agent phase only (the same solo policy),
#   - the adapter's input standardised per sample (model.adapter_input_norm=layer),
#   - a 10x learning rate for the adapters (5e-3),
#   - 3x the multi-agent frames (180k).
#   reproduce/tries.sh --scale mini [--seeds 0] [options of reproduce/common.sh]
source "$(dirname "$0")/common.sh"
if [[ "$SCALE" != mini ]]; then
  echo "tries.sh changes the mini scale's budget (e.g. its 60k frames to 180k): use --scale mini" >&2
  exit 2
fi
for change in "algorithm.entropy_coef=0.01 +solo.algorithm.entropy_coef=0.0" \
              "model.adapter_input_norm=layer" "model.lr=5e-3" "experiment.max_n_frames=180000"; do
  # shellcheck disable=SC2086 # one change may be two overrides
  sweep fig3 layers/mlp layers/pogema_resnet model=mates $change
done
finish fig3
