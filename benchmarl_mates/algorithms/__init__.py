"""MATES' variants of BenchMARL's algorithms, by BenchMARL registry name."""
from benchmarl_mates.algorithms.ippo import MatesIppoConfig
from benchmarl_mates.algorithms.isac import MatesIsacConfig

MATES_ALGORITHMS = {"ippo": MatesIppoConfig, "isac": MatesIsacConfig}
