# The POGEMA backbone after Follower: Conv2d(2,64,3,p1), one residual block, ReLU,
# flatten (7,744), Linear head; one encoder shared by actor and critic.
# As the actor (Classic MARL on POGEMA), it brings the same network as its critic and an
# experiment that runs on a plain install.
defaults:
  - _self_
  - override /model@_global_.critic_model: layers/pogema_resnet
  - override /experiment@_global_.experiment: mates

name: pogema_resnet
num_channels: 64
num_res_blocks: 1
