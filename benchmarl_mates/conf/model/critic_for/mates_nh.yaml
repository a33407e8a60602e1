# MATES-NH critic: V_solo(C_V(o)), its own adapter; the value head stays frozen.
defaults:
  - /model/layers/mates@_here_
  - _self_

train_head: false
adapter_init: ${model.adapter_init}
adapter_input_norm: ${model.adapter_input_norm}
lr: ${model.lr}
check_finite: ${model.check_finite}
