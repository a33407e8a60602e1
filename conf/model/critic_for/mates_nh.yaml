# MATES-NH critic: V_solo(C_V(o)), its own adapter; the value head stays frozen.
defaults:
  - /model/mates@_here_
  - _self_

train_head: False
adapter_init: ${model.adapter_init}
lr: ${model.lr}
