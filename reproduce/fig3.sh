#!/usr/bin/env bash
# Fig. 3, generalisation across team sizes: the final policies of Fig. 2's runs (trained
# here if fig2.sh has not) at 2-16 agents (VMAS) or 16-192 (POGEMA), held-out seeds,
# 30 episodes per size. Options: reproduce/common.sh, e.g.
#   reproduce/fig3.sh --scale mini
# Writes reproduce/results/fig3/<scale>/{raw.csv,team_sizes.csv,table.md,fig3.png}.
source "$(dirname "$0")/common.sh"
rm -f "$OUT/fig3/sweeps/"*.yaml
sweep fig3 layers/mlp layers/pogema_resnet model=mates,mates_nh model.adapter_init=plain,identity,solo_view
sweep fig3 layers/mlp layers/pogema_resnet model=CLASSIC,solo,solo_visible,finetune,pegmarl,r2bc
finish fig3
