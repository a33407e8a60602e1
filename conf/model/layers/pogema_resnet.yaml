# The POGEMA backbone after Follower: Conv2d(2,64,3,p1), one residual block, ReLU,
# flatten (7,744), Linear head; one encoder shared by actor and critic.
name: pogema_resnet
num_channels: 64
num_res_blocks: 1
