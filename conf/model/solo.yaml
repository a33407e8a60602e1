# Solo baseline: the frozen solo actor on every agent, no adapter, nothing trained.
name: frozen_backbone
# The task's solo network (see model/mates.yaml)
backbone: ${mates_backbone:}
checkpoint: ${oc.select:solo.checkpoint,null}
train_head: False
