"""benchmarl-mates: MATES (frozen single-agent policies, trainable observation adapters)
as a BenchMARL extension. ``register()`` adds its models, algorithms, tasks, Hydra schemas
and resolver to BenchMARL; it is idempotent and run on import."""

__version__ = "0.1.0"


def register() -> None:
    from hydra.core.config_store import ConfigStore

    from benchmarl.environments import _task_class_registry, task_config_registry
    from benchmarl.models import model_config_registry

    from benchmarl_mates.algorithms.ippo import MatesIppoConfig
    from benchmarl_mates.algorithms.isac import MatesIsacConfig
    from benchmarl_mates.models.frozen import FrozenBackboneConfig
    from benchmarl_mates.models.mates_mlp import MatesMlpConfig
    from benchmarl_mates.tasks.vmas import DiscoveryLidarTaskConfig, MatesVmasTask
    from benchmarl_mates.transfer.hydra_solo import register_resolver

    model_config_registry.update(
        {"mates_mlp": MatesMlpConfig, "frozen_backbone": FrozenBackboneConfig}
    )
    task_config_registry.update({"vmas/discovery_lidar": MatesVmasTask.DISCOVERY_LIDAR})
    _task_class_registry.update({"vmas_discovery_lidar": DiscoveryLidarTaskConfig})

    store = ConfigStore.instance()
    store.store(name="mates_ippo_config", group="algorithm", node=MatesIppoConfig)
    store.store(name="mates_isac_config", group="algorithm", node=MatesIsacConfig)
    store.store(
        name="vmas_discovery_lidar_config", group="task", node=DiscoveryLidarTaskConfig
    )
    register_resolver()


register()
