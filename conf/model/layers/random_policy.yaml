# Uniformly random actions from the action spec; no parameters.
name: random_policy
