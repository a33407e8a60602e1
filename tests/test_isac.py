"""MATES under ISAC: the solo actor and both solo Q-networks frozen in SACLoss' Q-slots
(online and target), one independent joint (observation, action) adapter per Q-network."""
import pytest
import torch

from benchmarl_mates.accounting import count_parameters, experiment_parameter_counts
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.models.mates import Mates
from conftest import ci_overrides, solo_tensors


def _isac(tmp_path, model, task="vmas/navigation"):
    overrides = ci_overrides(tmp_path, model, task)
    overrides[0] = "algorithm=isac"
    return experiment_from_overrides(overrides)


@pytest.fixture(scope="module", params=["mates", "mates_nh"])
def trained(request, tmp_path_factory):
    experiment = _isac(tmp_path_factory.mktemp(request.param), request.param)
    assert len(experiment.replay_buffers["agents"]) == 0  # no solo transition leaks in
    loss = experiment.losses["agents"]
    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    return request.param, experiment, before


def _solo_q(experiment):
    return solo_tensors(experiment.model_config.checkpoint, "qvalue")


def test_q_backbones_online_and_target_hold_the_solo_q_networks(trained):
    variant, experiment, _ = trained
    loss = experiment.losses["agents"]
    solo = _solo_q(experiment)
    assert all(v.shape[0] == 2 for v in solo.values())
    online = loss.qvalue_network_params.flatten_keys(".")
    target = loss.target_qvalue_network_params.flatten_keys(".")
    frozen = [n for n, p in online.items() if "backbone.model." in n and not p.requires_grad]
    assert len(frozen) == (6 if variant == "mates_nh" else 4)
    for name in frozen:
        suffix = name.split("backbone.model.", 1)[1]
        (value,) = [v for k, v in solo.items() if k.endswith(suffix)]
        for slot in range(2):  # solo Q-network i in slot i, online and target
            assert torch.equal(online[name][slot], value[slot]), (name, slot)
            assert torch.equal(target[name][slot], value[slot]), (name, slot)
    assert not torch.equal(solo["module.0.mlp.params.0.weight"][0], solo["module.0.mlp.params.0.weight"][1])


def test_frozen_actor_is_the_solo_actor(trained):
    _, experiment, _ = trained
    solo = solo_tensors(experiment.model_config.checkpoint, "actor")
    for policy in (experiment.losses["agents"].actor_network_params.flatten_keys("."), dict(experiment.policy.named_parameters())):
        backbone = {n: p for n, p in policy.items() if "backbone.model." in n}
        assert len(backbone) == 6
        for name, param in backbone.items():
            (value,) = [v for k, v in solo.items() if k.endswith(name.split("backbone.model.", 1)[1])]
            assert not param.requires_grad and torch.equal(param, value), name


def _mates_paths(network, batch, adapter_tensors):
    """``network``'s output and its gradients w.r.t. ``adapter_tensors``, by each of Mates'
    two paths."""
    (mates,) = [m for m in network.modules() if isinstance(m, Mates)]
    assert mates.flat_backbone  # BenchMARL's Mlp solo network
    results = []
    try:
        for flat in (True, False):
            mates.flat_backbone = flat
            out = network(batch.clone(False)).get(mates.out_key)
            results.append((out, torch.autograd.grad(out.square().sum(), adapter_tensors)))
    finally:
        mates.flat_backbone = True
    return results


def test_the_adapted_concatenation_goes_straight_into_the_mlp_backbone(trained):
    """The shortcut past the split and the backbone's own concatenation computes what the
    general path does, values and gradients, for the actor and a joint (o, a) Q-network."""
    _, experiment, _ = trained
    loss = experiment.losses["agents"]
    batch = experiment.replay_buffers["agents"].sample()
    slot = loss.qvalue_network_params[0]  # Q-network 0's tensors, as SACLoss holds them
    adapter = [t for k, t in slot.flatten_keys(".").items() if ".adapter." in f".{k}"]
    with slot.to_module(loss.qvalue_network):
        q = _mates_paths(loss.qvalue_network, batch, adapter)
    (policy,) = [m for m in experiment.policy.modules() if isinstance(m, Mates)]
    actor = _mates_paths(experiment.policy, batch, list(policy.adapter.parameters()))
    for (flat, flat_grads), (general, general_grads) in (q, actor):
        assert len(flat_grads) == 4 and all(g.abs().sum() > 0 for g in flat_grads)
        assert torch.equal(flat, general)
        assert all(torch.equal(a, b) for a, b in zip(flat_grads, general_grads))


def test_the_two_q_adapters_differ(trained):
    _, experiment, _ = trained
    q = experiment.losses["agents"].qvalue_network_params.flatten_keys(".")
    adapters = {n: p for n, p in q.items() if ".adapter." in n}
    assert len(adapters) == 4 and all(p.shape[0] == 2 for p in adapters.values())
    for name, param in adapters.items():
        assert not torch.equal(param[0], param[1]), name


def test_every_trainable_tensor_changed_and_only_those_are_optimised(trained):
    variant, experiment, before = trained
    loss = experiment.losses["agents"]
    trainable = {n: p for n, p in loss.named_parameters() if p.requires_grad}
    heads = [n for n in trainable if "backbone." in n]
    assert len(heads) == (0 if variant == "mates_nh" else 2)
    assert "log_alpha" in trainable
    for name, param in trainable.items():
        assert not torch.equal(param, before[name]), name
    in_optimizers = {id(p) for o in experiment.optimizers["agents"].values() for g in o.param_groups for p in g["params"]}
    assert in_optimizers == {id(p) for p in trainable.values()}


@pytest.mark.parametrize(
    "task,model,count",
    [
        ("vmas/navigation", "mates", 8_189), ("vmas/navigation", "mates_nh", 7_675),
        ("vmas/discovery_lidar", "mates", 13_220), ("vmas/discovery_lidar", "mates_nh", 12_706),
    ],
)
def test_table_i_isac_counts(tmp_path, task, model, count):
    experiment = _isac(tmp_path, model, task)
    counts = experiment_parameter_counts(experiment)["agents"]
    assert counts.trainable == count
    assert counts.parts["log_alpha"] == 1


@pytest.mark.parametrize("task,ours", [("vmas/navigation", 214_535), ("vmas/discovery_lidar", 224_519)])
def test_classic_isac_counts(tmp_path, task, ours):
    experiment = _isac(tmp_path, "layers/mlp", task)
    assert experiment_parameter_counts(experiment)["agents"].trainable == ours
    assert count_parameters(experiment.losses["agents"]).total == ours


def test_paper_classic_isac_count_includes_the_loss_scalars(trained):
    # Table I's Classic ISAC column (214,538 / 224,522) is 3 above what BenchMARL builds
    # (214,535 / 224,519): SACLoss' scalar buffers once trained (alpha_init, gamma,
    # target_entropy), the same in every variant's loss.
    _, experiment, _ = trained
    scalars = {
        n: b.numel() for n, b in experiment.losses["agents"].named_buffers() if not n.startswith("target_")
    }
    assert sum(scalars.values()) == 3, scalars


def _side(loss, name):
    params = getattr(loss, name).flatten_keys(".")
    return {k: p.detach().clone() for k, p in params.items() if p.requires_grad}


def test_critic_warmup_holds_the_actor_and_temperature_while_the_q_side_trains(tmp_path):
    from benchmarl.experiment.callback import Callback

    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation")
    overrides[0] = "algorithm=isac"
    # the CI experiment collects 600 frames per batch: the first batch trains the Q side only
    experiment = experiment_from_overrides([*overrides, "algorithm.critic_warmup_frames=600"])
    loss = experiment.losses["agents"]
    states = []

    class AfterEachBatch(Callback):
        def on_train_end(self, training_td, group):
            states.append((_side(loss, "actor_network_params"), _side(loss, "qvalue_network_params"),
                           loss.log_alpha.detach().clone()))

    callback = AfterEachBatch()
    callback.experiment = experiment
    experiment.callbacks = [*experiment.callbacks, callback]
    start = (_side(loss, "actor_network_params"), _side(loss, "qvalue_network_params"), loss.log_alpha.detach().clone())
    experiment.run()
    (actor_0, q_0, alpha_0), (actor_1, q_1, alpha_1), (actor_2, _, alpha_2) = start, *states
    assert actor_0 and all(torch.equal(p, actor_0[k]) for k, p in actor_1.items())  # held
    assert torch.equal(alpha_1, alpha_0)
    assert all(not torch.equal(p, q_0[k]) for k, p in q_1.items())  # the Q side trained
    # the batch after the warm-up trains the actor and the temperature
    assert all(not torch.equal(p, actor_1[k]) for k, p in actor_2.items())
    assert not torch.equal(alpha_2, alpha_1)


def test_the_solo_phase_has_no_critic_warmup(tmp_path):
    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation")
    overrides[0] = "algorithm=isac"
    experiment = experiment_from_overrides([*overrides, "algorithm.critic_warmup_frames=600"])
    assert experiment.algorithm.critic_warmup_frames == 600
    from benchmarl_mates.prerequisites.step import plain_algorithm_config

    assert plain_algorithm_config(experiment.algorithm_config, "isac").critic_warmup_frames == 0
