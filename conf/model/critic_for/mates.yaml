# MATES critic: V_solo(C_V(o)), its own adapter; the value head (last Linear) trains.
defaults:
  - /model/mates@_here_
  - _self_

train_head: True
adapter_init: ${model.adapter_init}
lr: ${model.lr}
