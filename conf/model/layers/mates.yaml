# MATES on any observation: MatesMlp for flat ones (VMAS), MatesCnn for images (POGEMA),
# picked from the observation when the model is built. model=mates is the method (with
# its critic); this file is the model alone, as BenchMARL's model=layers/<name>.
name: mates
# The solo network (frozen): a BenchMARL model config dict; null: the task's (BenchMARL's
# MLP [256, 256] Tanh for VMAS, the Follower ResNet for POGEMA), filled in by MATES' algorithms
backbone: null
# The solo experiment's BenchMARL checkpoint; null: solo.checkpoint, or the solo phase's
checkpoint: null
# Train the backbone's last layer (for critics: MATES' value head)
train_head: false
# identity: x + C(x) with the last layer zeroed, so the MATES policy equals the solo
# policy when multi-agent training starts; solo_view: SoloView(x) + C(x), last layer zeroed,
# so it starts as the paper's Solo (N_i as the single-agent counterpart shows it); plain:
# the paper's adapter C(x), freshly initialised. identity is the default because the
# evidence supports it: on Navigation (IPPO, 60k frames, seeds 0-2, reproduce/fig3.sh --scale mini) plain completed 0% of the
# episodes at every team size, identity about 100% (README, "Reproducing the paper").
adapter_init: identity
# none: the adapter reads (o_i, N_i) as it is (the paper's); layer: standardised per sample
# over its features first (no parameters; the residual adds the raw input)
adapter_input_norm: none
# Flat observations (MatesMlp): Linear(d, 64) -> Tanh -> Linear(64, d)
adapter_num_cells: [64]
adapter_activation_class: torch.nn.Tanh
# Image observations (MatesCnn): Conv2d(C, 32, 3, p1) -> ReLU -> Conv2d(32, C, 3, p1)
adapter_channels: 32
# A frozen randomly initialised backbone instead of the solo network (ablation)
random_backbone: false
# Which Q-network of a multi-Q solo critic the module is built from (ISAC sets 0)
q_slot: null
# Learning rate of this model's trainable tensors (null: experiment.lr)
lr: null
# Where N_i is and what the single-agent counterpart shows there; null: filled in by MATES'
# algorithms for a model that needs it (model=solo, adapter_init=solo_view)
solo_view: null
# Stop at the first nan/inf input, naming its key and agents (a check on every forward)
check_finite: false
