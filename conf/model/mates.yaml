# MATES actor: pi_solo(a | C_phi(o)), the solo actor frozen behind a trainable adapter.
# The critic (critic_for/mates.yaml) is the solo critic behind its own adapter.
defaults:
  - /model/layers/mlp@backbone  # the solo network: BenchMARL's MLP [256, 256], Tanh
  - _self_

name: mates_mlp

# The solo experiment's BenchMARL checkpoint; set solo.checkpoint=<path> to use your own,
# leave it to train (or reuse from the cache) the solo phase automatically.
checkpoint: ${oc.select:solo.checkpoint,null}
# Train the backbone's last layer (only meaningful for critics: the value head)
train_head: False
# Adapter C_phi: Linear(d, 64) -> Tanh -> Linear(64, d) (paper, Section V)
adapter_num_cells: [64]
adapter_activation_class: torch.nn.Tanh
# plain: the paper's adapter; identity: x + MLP(x) with the last layer zeroed, so the
# MATES policy equals the solo policy when multi-agent training starts
adapter_init: plain
# Learning rate of this model's trainable tensors (null: experiment.lr)
lr: null
