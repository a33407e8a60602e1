"""benchmarl-mates: MATES (frozen single-agent policies, trainable observation adapters)
as a BenchMARL extension. ``register()`` adds its models, algorithms, tasks and Hydra
nodes to BenchMARL; it is idempotent and run on import."""

__version__ = "0.2.0"


def register() -> None:
    from hydra.core.config_store import ConfigStore

    from benchmarl.environments import _task_class_registry, task_config_registry
    from benchmarl.models import model_config_registry

    from benchmarl_mates.algorithms.classes import PREREQUISITE_STEP
    from benchmarl_mates.algorithms.variants import MATES_CONFIGS
    from benchmarl_mates.algorithms.pegmarl import PegMarlIppoConfig, PegMarlIsacConfig
    from benchmarl_mates.algorithms.r2bc import R2bcIppoConfig, R2bcIsacConfig
    from benchmarl_mates.methods import ALL_ALGORITHMS, METHODS, RunSchema, actor_node, critic_node, variant_node
    from benchmarl_mates.models import package_model_configs
    from benchmarl_mates.models.critic_mlp import CriticMlpConfig
    from benchmarl_mates.prerequisites.step import prepare
    from benchmarl_mates.tasks.pogema.task import PogemaLifelongTaskConfig, PogemaTask
    from benchmarl_mates.tasks.registry import register_task_plugins
    from benchmarl_mates.tasks.vmas import DiscoveryLidarTaskConfig, MatesVmasTask

    PREREQUISITE_STEP[:] = [prepare]  # run by every MATES config's get_algorithm (algorithms/classes.py)
    model_config_registry.update({c.registry_name: c for c in package_model_configs()})
    model_config_registry["critic_mlp"] = CriticMlpConfig
    task_config_registry.update(
        {"vmas/discovery_lidar": MatesVmasTask.DISCOVERY_LIDAR, "pogema/lifelong": PogemaTask.LIFELONG}
    )
    _task_class_registry.update(
        {"vmas_discovery_lidar": DiscoveryLidarTaskConfig, "pogema_lifelong": PogemaLifelongTaskConfig}
    )

    store = ConfigStore.instance()
    for name, config in MATES_CONFIGS.items():
        store.store(name=f"mates_{name}_config", group="algorithm", node=config)
    store.store(name="pegmarl_ippo_config", group="algorithm", node=PegMarlIppoConfig)
    store.store(name="pegmarl_isac_config", group="algorithm", node=PegMarlIsacConfig)
    store.store(name="r2bc_ippo_config", group="algorithm", node=R2bcIppoConfig)
    store.store(name="r2bc_isac_config", group="algorithm", node=R2bcIsacConfig)
    store.store(name="vmas_discovery_lidar_config", group="task", node=DiscoveryLidarTaskConfig)
    store.store(name="pogema_lifelong_config", group="task", node=PogemaLifelongTaskConfig)
    store.store(name="mates_run_schema", node=RunSchema, package="_global_")
    register_task_plugins()  # a user's own tasks, from their packages' benchmarl_mates.tasks entry points
    # BenchMARL's layers/mlp with the critic's own learning rate (models/critic_mlp.py)
    store.store(name="critic_mlp", group="model/layers",
                node={"defaults": ["/model/layers/mlp@_here_", "_self_"], "name": "critic_mlp", "lr": None})
    for config in package_model_configs():
        if not config.has_own_yaml():
            store.store(name=config.registry_name, group="model/layers", node=config.layers_node())
    for name, method in METHODS.items():
        if not name.startswith("layers/"):
            store.store(name=name, group="model", node=actor_node(name, method))
            for algorithm in ALL_ALGORITHMS:  # every one, so that an unsupported one is named, not missed
                store.store(name=algorithm, group=f"model/critic_for/{name}", node=critic_node(method, algorithm))
        for algorithm in method.algorithms:
            store.store(
                name=algorithm,
                group=f"mates_variant/{name}",
                package="_global_",
                node=variant_node(method, algorithm),
            )


register()
