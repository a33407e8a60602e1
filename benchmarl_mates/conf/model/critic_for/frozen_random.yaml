# Frozen random backbone: MATES' critic on a frozen random network; adapter and value
# head train.
defaults:
  - /model/layers/mates@_here_
  - _self_

train_head: true
random_backbone: true
adapter_init: ${model.adapter_init}
adapter_input_norm: ${model.adapter_input_norm}
lr: ${model.lr}
check_finite: ${model.check_finite}
