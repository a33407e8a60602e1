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
    from benchmarl_mates.models.backbones import register_resolver as register_backbones
    from benchmarl_mates.models.frozen import FrozenBackboneConfig
    from benchmarl_mates.models.mates import MatesConfig
    from benchmarl_mates.models.mates_cnn import MatesCnnConfig
    from benchmarl_mates.models.mates_mlp import MatesMlpConfig
    from benchmarl_mates.models.pogema_resnet import PogemaResNetConfig
    from benchmarl_mates.tasks.pogema.task import PogemaLifelongTaskConfig, PogemaTask
    from benchmarl_mates.tasks.vmas import DiscoveryLidarTaskConfig, MatesVmasTask
    from benchmarl_mates.transfer.hydra_solo import register_resolver

    model_config_registry.update(
        {
            "mates": MatesConfig,
            "mates_mlp": MatesMlpConfig,
            "mates_cnn": MatesCnnConfig,
            "frozen_backbone": FrozenBackboneConfig,
            "pogema_resnet": PogemaResNetConfig,
        }
    )
    task_config_registry.update(
        {
            "vmas/discovery_lidar": MatesVmasTask.DISCOVERY_LIDAR,
            "pogema/lifelong": PogemaTask.LIFELONG,
        }
    )
    _task_class_registry.update(
        {
            "vmas_discovery_lidar": DiscoveryLidarTaskConfig,
            "pogema_lifelong": PogemaLifelongTaskConfig,
        }
    )

    store = ConfigStore.instance()
    store.store(name="mates_ippo_config", group="algorithm", node=MatesIppoConfig)
    store.store(name="mates_isac_config", group="algorithm", node=MatesIsacConfig)
    store.store(
        name="vmas_discovery_lidar_config", group="task", node=DiscoveryLidarTaskConfig
    )
    store.store(name="pogema_lifelong_config", group="task", node=PogemaLifelongTaskConfig)
    register_resolver()
    register_backbones()


register()
