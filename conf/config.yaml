# Shadows BenchMARL's primary config.yaml (it comes first on the search path).
# The defaults are BenchMARL's, plus three hooks keyed on the actor's choice (${model}):
#   experiment: default_for/<actor>  -> BenchMARL's base_experiment for every BenchMARL
#                                       model; a runnable csv/no-render one for MATES
#   critic: critic_for/<actor>       -> layers/mlp for every BenchMARL model (as BenchMARL);
#                                       the adapted solo critic for MATES
#   mates_variant: <actor>/<algo>    -> optional, only exists for MATES models: the
#                                       MATES algorithm class and the `solo` node
# Explicit experiment=..., model@critic_model=... on the command line still win.
# An actor model outside BenchMARL's and this package's needs those two overrides.
defaults:
  - experiment: default_for/${model}
  - algorithm: ???
  - task: ???
  - model: layers/mlp
  - model@critic_model: critic_for/${model}
  - optional mates_variant: ${model}/${algorithm}
  - _self_

seed: 0
