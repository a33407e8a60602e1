# Solo baseline: the frozen solo actor on every agent, no adapter, nothing trained.
defaults:
  - /model/layers/mlp@backbone
  - _self_

name: frozen_backbone
checkpoint: ${oc.select:solo.checkpoint,null}
train_head: False
