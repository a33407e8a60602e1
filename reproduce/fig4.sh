#!/usr/bin/env bash
# Fig. 4, ablations across team sizes: MATES (both adapter initialisations) against Solo,
# the random policy, the adapter alone and MATES on a frozen random backbone.
# Options: reproduce/common.sh, e.g.
#   reproduce/fig4.sh --scale mini
# Writes reproduce/results/fig4/<scale>/{raw.csv,team_sizes.csv,table.md,fig4.png}.
source "$(dirname "$0")/common.sh"
rm -f "$OUT/fig4/sweeps/"*.yaml
sweep fig4 layers/mlp layers/pogema_resnet model=mates model.adapter_init=plain,identity,solo_view
sweep fig4 layers/mlp layers/pogema_resnet model=solo,solo_visible,random,adapter_only,frozen_random
finish fig4
