# The adapter's architecture alone as the network, trained from scratch.
name: adapter_only
# Flat observations: Linear(d, 64) -> Tanh -> Linear(64, out)
adapter_num_cells: [64]
adapter_activation_class: torch.nn.Tanh
# Images: Conv2d(C, 32, 3, p1) -> ReLU -> Conv2d(32, C, 3, p1), then Linear(C*H*W, out)
adapter_channels: 32
# Learning rate of the network (null: experiment.lr)
lr: null
