# R2BC has no critic; BenchMARL composes one, which is never built.
defaults:
  - /model/layers/finetune@_here_
  - _self_

random_backbone: true
