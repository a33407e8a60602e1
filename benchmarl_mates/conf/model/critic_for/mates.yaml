# MATES critic: V_solo(C_V(o)) (Q_solo(C_Q(o, a)) under ISAC), its own adapter; the value
# head (last Linear) trains.
defaults:
  - /model/layers/mates@_here_
  - _self_

train_head: true
adapter_init: ${model.adapter_init}
adapter_input_norm: ${model.adapter_input_norm}
lr: ${model.lr}
check_finite: ${model.check_finite}
