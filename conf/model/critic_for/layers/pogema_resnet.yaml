# Classic MARL on POGEMA: the critic is the same network (its encoder is the actor's).
defaults:
  - /model/layers/pogema_resnet@_here_
