# PegMARL (model=pegmarl): discriminators on the solo expert's demonstrations shape each
# agent's native reward: r_hat = r - eta * D_bar(o, a, o') * log(1 - D(o, a)).
# Weight of the shaping term
eta: 0.3
# Expert transitions (o, a, o') rolled out from the solo policy in the single-agent
# counterpart, cached: 10,000 is 100 Navigation episodes, about 1.5 times one collected
# batch of BenchMARL's default experiment, enough that a 256-sample minibatch rarely
# repeats within an iteration, and seconds to roll out on a CPU
demonstrations: 10000
# The expert's deterministic actions (the policy's mode) rather than samples
deterministic_demonstrations: true
# Discriminator minibatch updates per collected batch (behaviour and transition each)
updates: 10
# Expert and agent samples per discriminator minibatch
batch_size: 256
# Hidden width of both discriminators' two Tanh layers
hidden: 64
# Gradient penalty weight lambda, as in the reference implementation
gradient_penalty: 10.0
# Adam learning rate of the discriminators
lr: 0.0003
# What the discriminators read: full, the whole observation (o_i, N_i); own, o_i alone.
# The demonstrations come from the single-agent counterpart, where N_i reads "nobody there"
discriminator_input: full
