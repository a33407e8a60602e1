# The solo network, frozen (the Solo baseline's actor and critic).
name: frozen_backbone
# The solo network's model config dict; null: the task's, filled in by MATES' algorithms
backbone: null
# The solo experiment's BenchMARL checkpoint; null: solo.checkpoint, or the solo phase's
checkpoint: null
# Keep the last layer trainable
train_head: false
# Show the network N_i as the single-agent counterpart shows it (the paper's Solo)
mask_neighbours: false
# Keep the random initialisation instead of loading solo weights (must be asked for)
random_backbone: false
q_slot: null
lr: null
# Where N_i is and what the single-agent counterpart shows there; null: filled in by MATES'
# algorithms for a model that needs it (model=solo, adapter_init=solo_view)
solo_view: null
