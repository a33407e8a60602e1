# The solo network, all of it trained from the solo weights (full fine-tuning); a wider
# multi-agent observation gets zero-initialised input columns.
name: finetune
backbone: null
checkpoint: null
random_backbone: false
q_slot: null
lr: null
