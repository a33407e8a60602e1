#!/usr/bin/env bash
# Fig. 2, task completion during training: MATES and MATES-NH (both adapter
# initialisations) against the direct (Solo, Classic MARL, Full fine-tuning) and the
# expert-guided baselines (PegMARL, R2BC). Options: reproduce/common.sh, e.g.
#   reproduce/fig2.sh --scale mini
# Writes reproduce/results/fig2/<scale>/{raw.csv,curves.csv,table.md,fig2a.png,fig2b.png}.
source "$(dirname "$0")/common.sh"
rm -f "$OUT/fig2/sweeps/"*.yaml
sweep fig2 layers/mlp layers/pogema_resnet model=mates,mates_nh model.adapter_init=plain,identity,solo_view
sweep fig2 layers/mlp layers/pogema_resnet model=CLASSIC,solo,solo_visible,finetune,pegmarl,r2bc
finish fig2
