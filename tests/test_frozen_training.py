"""After a few MATES iterations: frozen tensors bit-identical to the solo checkpoint where
training reads them (loss module, collector policy), adapters changed, optimizers clean."""
import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.models.roles import ADAPTER, VALUE_HEAD
from conftest import assert_roles_applied, ci_overrides, roles, solo_tensors


def _solo_name(param_name):
    """``...backbone.model.mlp.params.0.weight`` -> ``mlp.params.0.weight``."""
    return param_name.split("backbone.model.", 1)[1]


def _solo_value(solo, param_name):
    (value,) = [v for k, v in solo.items() if k.endswith(_solo_name(param_name))]
    return value


@pytest.fixture(scope="module", params=["mates", "mates_nh"])
def trained(request, tmp_path_factory):
    experiment = experiment_from_overrides(
        ci_overrides(tmp_path_factory.mktemp(request.param), request.param)
    )
    loss = experiment.losses["agents"]
    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    return request.param, experiment, before


def _networks(experiment):
    loss = experiment.losses["agents"]
    checkpoint = experiment.model_config.checkpoint
    return [
        (dict(loss.actor_network_params.flatten_keys(".").items()), solo_tensors(checkpoint, "actor")),
        (dict(loss.critic_network_params.flatten_keys(".").items()), solo_tensors(checkpoint, "critic")),
    ]


def test_frozen_backbones_bit_identical_in_the_loss_module(trained):
    variant, experiment, _ = trained
    n_frozen = 0
    for params, solo in _networks(experiment):
        for name, param in params.items():
            if "backbone." in name and not param.requires_grad:
                assert torch.equal(param, _solo_value(solo, name)), name
                n_frozen += 1
    # 3 Linear layers x (weight, bias) per network; MATES trains the critic's last one
    assert n_frozen == (12 if variant == "mates_nh" else 10)


def test_value_head_trains_only_under_mates(trained):
    variant, experiment, before = trained
    loss = experiment.losses["agents"]
    params = dict(loss.named_parameters())
    head = [n for n, role in roles(loss).items() if role == VALUE_HEAD]
    trained_backbone = [n for n, p in params.items() if ".backbone." in n and p.requires_grad]
    assert sorted(trained_backbone) == sorted(head)
    if variant == "mates_nh":
        assert head == []
    else:  # the critic's last Linear(256, 1): weight and bias
        assert sorted(params[n].shape for n in head) == [(1,), (1, 256)]
        assert all(n.startswith("critic_network_params.") for n in head)
        for name in head:
            assert not torch.equal(params[name], before[name]), name


def test_collector_policy_reads_the_solo_weights(trained):
    _, experiment, _ = trained
    solo = solo_tensors(experiment.model_config.checkpoint, "actor")
    for policy in (experiment.policy, experiment.collector.policy):
        backbone = [(n, p) for n, p in policy.named_parameters() if "backbone." in n]
        assert len(backbone) == 6
        for name, param in backbone:
            assert not param.requires_grad
            assert torch.equal(param, _solo_value(solo, name)), name


def test_every_adapter_tensor_changed(trained):
    _, experiment, before = trained
    adapters = {n: p for n, p in experiment.losses["agents"].named_parameters() if ".adapter." in n}
    assert len(adapters) == 8  # 2 Linear layers x (weight, bias) x (actor, critic)
    for name, param in adapters.items():
        assert param.requires_grad
        assert not torch.equal(param, before[name]), name


def test_roles_say_what_trains(trained):
    _, experiment, _ = trained
    loss = experiment.losses["agents"]
    declared = assert_roles_applied(loss)
    for name, param in loss.named_parameters():
        assert (".adapter." in name) == (declared[name] == ADAPTER), name
        if not param.requires_grad:
            assert ".backbone." in name, name


def test_no_frozen_tensor_in_an_optimizer(trained):
    _, experiment, _ = trained
    in_optimizers = [
        p
        for optimizer in experiment.optimizers["agents"].values()
        for group in optimizer.param_groups
        for p in group["params"]
    ]
    assert in_optimizers and all(p.requires_grad for p in in_optimizers)
    frozen = [p for p in experiment.losses["agents"].parameters() if not p.requires_grad]
    assert frozen and not {id(p) for p in frozen} & {id(p) for p in in_optimizers}
