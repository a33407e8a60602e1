# The solo network, all of it trained from the solo weights (full fine-tuning); a wider
# multi-agent observation gets zero-initialised input columns.
name: finetune
backbone: null
checkpoint: null
random_backbone: false
q_slot: null
lr: null
# Where N_i is and what the single-agent counterpart shows there; null: filled in by MATES'
# algorithms for a model that needs it (model=solo, adapter_init=solo_view)
solo_view: null
