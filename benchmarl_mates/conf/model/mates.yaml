# MATES (model=mates): pi_solo(a | C_phi(o)), the solo actor frozen behind a trainable
# adapter; critic: critic_for/mates (own adapter, value head trained).
defaults:
  - layers/mates@_here_
  - _self_
  - override /model@_global_.critic_model: critic_for/mates
  - override /experiment@_global_.experiment: mates
