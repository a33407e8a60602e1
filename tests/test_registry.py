"""A good citizen of a user's BenchMARL: what this package registers works through
BenchMARL's generic paths (the loops of BenchMARL's own ``test/test_models.py``), and a
user's model added as BenchMARL's extending guide says composes as without the package."""
import shutil
from pathlib import Path

import benchmarl
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from torchrl.data import Categorical, Composite, Unbounded

from benchmarl.algorithms import algorithm_config_registry
from benchmarl.hydra_config import load_model_config_from_hydra
from benchmarl.models import model_config_registry
from benchmarl.models.common import SequenceModelConfig

from benchmarl_mates.compose import compose_config
from benchmarl_mates.models.package_config import PackageModelConfig
from benchmarl_mates.models.roles import SoloBackedConfig
from benchmarl_mates.tasks.pogema.task import follower_resnet
from benchmarl_mates.tasks.vmas import benchmarl_mlp

OURS = sorted(n for n, c in model_config_registry.items() if issubclass(c, PackageModelConfig))
IMAGE_MODELS = {"mates_cnn", "pogema_resnet"}
DECENTRALISED_ONLY = {"mates", "mates_mlp", "mates_cnn", "adapter_only", "pogema_resnet"}


def test_the_package_registers_its_models():
    assert OURS == sorted(
        ["adapter_only", "finetune", "frozen_backbone", "mates", "mates_cnn", "mates_mlp", "pogema_resnet", "random_policy"]
    )


@pytest.mark.parametrize("name", OURS)
def test_loading_simple_models(name):
    cfg = compose_config(["algorithm=mappo", "task=vmas/balance", f"model=layers/{name}"])
    assert load_model_config_from_hydra(cfg.model) == model_config_registry[name].get_from_yaml()


@pytest.mark.parametrize("name", OURS)
def test_loading_sequence_models(name):
    cfg = compose_config(
        [
            "algorithm=mappo", "task=vmas/balance", "model=sequence",
            f"model/layers@model.layers.l1={name}", f"model/layers@model.layers.l2={name}",
            "model.intermediate_sizes=[10]",
        ]
    )
    layer = model_config_registry[name].get_from_yaml()
    expected = SequenceModelConfig(model_configs=[layer, layer], intermediate_sizes=[10])
    assert load_model_config_from_hydra(cfg.model) == expected


def _specs(name, n_agents, image):
    observation = (n_agents, 2, 11, 11) if image else (n_agents, 2)
    inputs = {"observation": Unbounded(shape=observation)}
    if not image:
        inputs["other"] = Unbounded(shape=(n_agents, 3))
    input_spec = Composite({"agents": Composite(inputs, shape=(n_agents,))})
    output_spec = Composite({"agents": Composite({"out": Unbounded(shape=(n_agents, 4))}, shape=(n_agents,))})
    action_spec = Composite({"agents": Composite({"action": Categorical(4, shape=(n_agents,))}, shape=(n_agents,))})
    return input_spec, output_spec, action_spec


@pytest.mark.parametrize("share_params", [True, False])
@pytest.mark.parametrize("batch_size", [(), (2,), (3, 2)])
@pytest.mark.parametrize("name", OURS)
def test_models_forward_shape(name, share_params, batch_size, n_agents=3):
    """BenchMARL's spec-built loop: ``get_from_yaml()``, built from specs, run on a batch."""
    image = name in IMAGE_MODELS
    if image and not share_params:
        pytest.skip("the POGEMA networks share their parameters across agents")
    torch.manual_seed(0)
    config = model_config_registry[name].get_from_yaml()
    if isinstance(config, SoloBackedConfig):  # no solo run exists for random specs
        config.backbone = follower_resnet() if image else benchmarl_mlp()
        config.random_backbone = True
    input_spec, output_spec, action_spec = _specs(name, n_agents, image)
    build = dict(
        input_spec=input_spec, output_spec=output_spec, agent_group="agents",
        n_agents=n_agents, device="cpu", action_spec=action_spec, share_params=share_params,
    )
    model = config.get_model(input_has_agent_dim=True, centralised=False, **build)
    out = model(input_spec.rand().expand(batch_size))
    assert output_spec.expand(batch_size).is_in(out)
    if name in DECENTRALISED_ONLY:  # a centralised critic gets an error naming the fix
        config.is_critic = True
        with pytest.raises(ValueError, match="centralised"):
            config.get_model(input_has_agent_dim=True, centralised=True, **build)


@pytest.fixture
def user_conf(tmp_path):
    """A model added as BenchMARL's extending guide says: conf/model/layers/custommodel.yaml."""
    layers = tmp_path / "model" / "layers"
    layers.mkdir(parents=True)
    (layers / "custommodel.yaml").write_text(
        "name: mlp\nnum_cells: [32]\nlayer_class: torch.nn.Linear\nactivation_class: torch.nn.ReLU\n"
        "activation_kwargs: null\nnorm_class: null\nnorm_kwargs: null\nnum_feature_dims: 1\n"
    )
    return tmp_path


@pytest.mark.parametrize("algorithm", list(algorithm_config_registry))
def test_a_users_model_composes_as_without_the_package(user_conf, tmp_path, algorithm):
    overrides = [f"algorithm={algorithm}", "task=vmas/balance", "model=layers/custommodel", f"hydra.searchpath=[file://{user_conf}]"]
    ours = compose_config(overrides)
    plain = tmp_path / "benchmarl_conf_copy"  # BenchMARL's conf, which the plugin leaves alone
    shutil.copytree(Path(benchmarl.__file__).parent / "conf", plain)
    with initialize_config_dir(version_base=None, config_dir=str(plain)):
        alone = compose(config_name="config", overrides=overrides)

    def job(cfg):
        return {k: v for k, v in OmegaConf.to_container(cfg, resolve=False).items() if k != "hydra"}

    assert job(ours) == job(alone)
    assert ours.model.num_cells == [32] and ours.critic_model.name == "mlp"
