# MATES actor: pi_solo(a | C_phi(o)), the solo actor frozen behind a trainable adapter.
# The critic (critic_for/mates.yaml) is the solo critic behind its own adapter.
name: mates

# The solo network (frozen): the task's default, BenchMARL's MLP [256, 256] Tanh for
# VMAS, the Follower ResNet for POGEMA; any BenchMARL model config dict may replace it.
backbone: ${mates_backbone:}
# The solo experiment's BenchMARL checkpoint; set solo.checkpoint=<path> to use your own,
# leave it to train (or reuse from the cache) the solo phase automatically.
checkpoint: ${oc.select:solo.checkpoint,null}
# Train the backbone's last layer (only meaningful for critics: the value head)
train_head: False
# plain: the paper's adapter; identity: x + C(x) with the last layer zeroed, so the
# MATES policy equals the solo policy when multi-agent training starts
adapter_init: plain
# Flat observations (MatesMlp): Linear(d, 64) -> Tanh -> Linear(64, d)
adapter_num_cells: [64]
adapter_activation_class: torch.nn.Tanh
# Image observations (MatesCnn): Conv2d(C, 32, 3, p1) -> ReLU -> Conv2d(32, C, 3, p1)
adapter_channels: 32
# Learning rate of this model's trainable tensors (null: experiment.lr)
lr: null
