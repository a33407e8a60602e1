# MATES for image observations: Conv2d(C, 32, 3, p1) -> ReLU -> Conv2d(32, C, 3, p1)
# before the frozen solo network (fields as in layers/mates.yaml).
name: mates_cnn
backbone: null
checkpoint: null
train_head: false
adapter_init: identity
adapter_input_norm: none
adapter_channels: 32
random_backbone: false
q_slot: null
lr: null
# Where N_i is and what the single-agent counterpart shows there; null: filled in by MATES'
# algorithms for a model that needs it (model=solo, adapter_init=solo_view)
solo_view: null
check_finite: false
