# The solo network, frozen (the Solo baseline's actor and critic).
name: frozen_backbone
# The solo network's model config dict; null: the task's, filled in by MATES' algorithms
backbone: null
# The solo experiment's BenchMARL checkpoint; null: solo.checkpoint, or the solo phase's
checkpoint: null
# Keep the last layer trainable
train_head: false
# Keep the random initialisation instead of loading solo weights (must be asked for)
random_backbone: false
q_slot: null
lr: null
