# R2BC (model=r2bc): the accumulated behaviour-cloning dataset.
# Expert-labelled (o_i, a_expert) pairs kept, the newest first (one label per collected
# frame: the round robin hands one agent per step to the expert). 1,000,000 holds every
# label of a mini-scale run (60k frames) and the last third of a paper-scale one (3M);
# it takes about 90 MB on Navigation (18 features) and 1 GB on POGEMA (2 x 11 x 11).
dataset_labels: 1000000
