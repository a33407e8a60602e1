# MATES for flat observations: Linear(d, 64) -> Tanh -> Linear(64, d) before the frozen
# solo network (fields as in layers/mates.yaml).
name: mates_mlp
backbone: null
checkpoint: null
train_head: false
adapter_init: identity
adapter_input_norm: none
adapter_num_cells: [64]
adapter_activation_class: torch.nn.Tanh
random_backbone: false
q_slot: null
lr: null
# Where N_i is and what the single-agent counterpart shows there; null: filled in by MATES'
# algorithms for a model that needs it (model=solo, adapter_init=solo_view)
solo_view: null
check_finite: false
