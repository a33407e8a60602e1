"""Every model-level method of the paper (Fig. 2-4) in every cell it is run in (IPPO:
POGEMA, Navigation, Discovery; ISAC: Navigation, Discovery), at CI size: what trains,
what is frozen, and the method's own behaviour (the other algorithms: test_algorithms.py)."""
import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.algorithms.common import MatesAlgorithm
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.methods import model_level_methods
from benchmarl_mates.models.roles import SoloBackedConfig
from conftest import assert_roles_applied, solo_run, solo_tensors

POGEMA_SMALL = ["task.num_agents=4", "task.size=12", "task.episode_length=20"]
CELLS = {
    ("ippo", "pogema/lifelong"): POGEMA_SMALL,
    ("ippo", "vmas/navigation"): [],
    ("ippo", "vmas/discovery_lidar"): [],
    ("isac", "vmas/navigation"): [],
    ("isac", "vmas/discovery_lidar"): [],
}
METHODS = ["classic", *model_level_methods()]
#: Methods that load the solo network (and so run the solo phase).
LOADS_SOLO = {"mates", "mates_nh", "solo", "solo_visible", "finetune"}


def _model(method, task):
    if method == "classic":
        return "layers/pogema_resnet" if task.startswith("pogema") else "layers/mlp"
    return method


def _build(folder, method, algorithm, task, *extra):
    return experiment_from_overrides(
        [
            f"algorithm={algorithm}", f"model={_model(method, task)}", f"task={task}",
            "experiment=ci", f"experiment.save_folder={folder}", *CELLS[algorithm, task], *extra,
        ]
    )


@pytest.fixture(scope="module")
def classic_counts(tmp_path_factory):
    """Classic MARL's trainable count per cell (the full network)."""
    folder = tmp_path_factory.mktemp("classic")
    return {
        cell: experiment_parameter_counts(_build(folder, "classic", *cell))["agents"].trainable
        for cell in CELLS
    }


def _adapter_only_count(experiment, algorithm, task):
    """Linear(d,64)-Tanh-Linear(64,out) per network (VMAS); POGEMA: the two-conv adapter
    (1,186) shared, plus Linear(242, 5) and Linear(242, 1)."""
    if task.startswith("pogema"):
        return 1_186 + (242 * 5 + 5) + (242 + 1)
    d = experiment.observation_spec["agents", "observation"].shape[-1]
    a = experiment.action_spec["agents", "action"].shape[-1]

    def mlp(n_in, n_out):
        return n_in * 64 + 64 + 64 * n_out + n_out

    if algorithm == "ippo":
        return mlp(d, 2 * a) + mlp(d, 1)
    return mlp(d, 2 * a) + 2 * mlp(d + a, 1) + 1  # two Q-networks and log-alpha


#: the default suite trains MATES in every cell and every method on Navigation with IPPO;
#: ``-m slow`` the rest of the grid
DEFAULT_CELLS = {(m, *c) for m in METHODS for c in CELLS if m == "mates" or c == ("ippo", "vmas/navigation")}


@pytest.mark.parametrize("method,algorithm,task", [
    pytest.param(m, *c, marks=() if (m, *c) in DEFAULT_CELLS else pytest.mark.slow) for c in CELLS for m in METHODS
])
def test_method_cell_trains_what_it_should(tmp_path, classic_counts, method, algorithm, task, capsys):
    experiment = _build(tmp_path, method, algorithm, task)
    printed = capsys.readouterr().out
    loss = experiment.losses["agents"]
    declared = assert_roles_applied(loss) if method != "classic" else {}  # BenchMARL's models declare none
    counts = experiment_parameter_counts(experiment)["agents"]
    ours = isinstance(experiment.algorithm, MatesAlgorithm)  # not BenchMARL's own IPPO/ISAC
    assert ours == (method != "classic" or task.startswith("pogema"))
    assert (f"trainable {counts.trainable:,} of {counts.total:,}" in printed) == ours  # at setup

    loads = [c for c in (experiment.model_config, experiment.critic_model_config) if isinstance(c, SoloBackedConfig) and c.needs_solo_checkpoint()]
    assert bool(loads) == (method in LOADS_SOLO)
    assert ("solo phase" in printed) == (method in LOADS_SOLO)

    expected = {
        "classic": classic_counts[algorithm, task],
        "finetune": classic_counts[algorithm, task],  # every parameter of the solo network
        "random": 0,
        "solo": 0,
        "solo_visible": 0,
        "adapter_only": _adapter_only_count(experiment, algorithm, task),
    }
    if method in expected:
        assert counts.trainable == expected[method]
    else:  # MATES' adapters (and value heads), on a solo or random frozen backbone
        assert 0 < counts.trainable < 0.08 * classic_counts[algorithm, task]

    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    if method != "classic":
        assert assert_roles_applied(loss) == declared
    params = dict(loss.named_parameters())
    for name, param in params.items():
        log_alpha = name.rsplit(".", 1)[-1] == "log_alpha"
        if param.requires_grad and not log_alpha:
            assert not torch.equal(param, before[name]), f"{name} did not train"
        elif not param.requires_grad:
            assert torch.equal(param, before[name]), f"frozen {name} changed"
    if algorithm == "isac":  # frozen Q-network parts: target copies stay the online ones
        online = loss.qvalue_network_params.flatten_keys(".")
        target = loss.target_qvalue_network_params.flatten_keys(".")
        for key, param in online.items():
            if not param.requires_grad:
                assert torch.equal(target[key], param), key
    in_optimizers = {id(p) for o in experiment.optimizers["agents"].values() for g in o.param_groups for p in g["params"]}
    assert in_optimizers == {id(p) for p in params.values() if p.requires_grad}


@pytest.mark.parametrize("algorithm", ["ippo", "isac"])
def test_finetune_starts_from_the_solo_weights_all_trainable(tmp_path, algorithm):
    experiment = _build(tmp_path, "finetune", algorithm, "vmas/navigation")
    loss = experiment.losses["agents"]
    checkpoint = experiment.model_config.checkpoint
    networks = [("actor", loss.actor_network_params)]
    networks.append(("critic", loss.critic_network_params) if algorithm == "ippo" else ("qvalue", loss.qvalue_network_params))
    for network, params in networks:
        solo = solo_tensors(checkpoint, network)
        params = params.flatten_keys(".")
        assert len(params.keys()) == len(solo) == 6
        for name, param in params.items():
            assert param.requires_grad, name
            (value,) = [v for k, v in solo.items() if name.endswith(k[k.index("mlp."):])]
            assert torch.equal(param, value), name  # ISAC: each Q-network from its solo slot
    if algorithm == "isac":
        first = loss.qvalue_network_params.flatten_keys(".")
        (weight,) = [p for n, p in first.items() if n.endswith("params.0.weight")]
        assert not torch.equal(weight[0], weight[1])  # two distinct solo Q-networks


def test_finetune_widens_the_input_layer_with_zero_columns(tmp_path):
    # A solo policy trained without the agent lidar sees 6 features (o_i); the team sees 18
    # (o_i, then N_i: 12 lidar rays). Full fine-tuning widens its first layer.
    checkpoint = solo_run(tmp_path, cache=tmp_path / "narrow", collisions=False).checkpoint()
    experiment = _build(tmp_path, "finetune", "ippo", "vmas/navigation", f"solo.checkpoint={checkpoint}")
    loss = experiment.losses["agents"]
    for network, params in (("actor", loss.actor_network_params), ("critic", loss.critic_network_params)):
        solo = solo_tensors(checkpoint, network)
        for name, param in params.flatten_keys(".").items():
            (value,) = [v for k, v in solo.items() if name.endswith(k[k.index("mlp."):])]
            if name.endswith("params.0.weight"):
                assert value.shape == (256, 6) and param.shape == (256, 18)
                assert torch.equal(param[:, :6], value) and not param[:, 6:].any()
            else:
                assert torch.equal(param, value), name
    # So at step 0 the network computes the solo function of o_i: N_i changes nothing.
    batch = experiment.test_env.rollout(3, experiment.policy)
    blind = batch.clone()
    blind["agents", "observation"][..., 6:] = torch.randn_like(blind["agents", "observation"][..., 6:])
    actor = loss.actor_network
    with torch.no_grad():
        assert torch.equal(actor(batch.clone())["agents", "loc"], actor(blind)["agents", "loc"])


def test_narrower_solo_is_refused_by_the_frozen_backbone(tmp_path):
    checkpoint = solo_run(tmp_path, cache=tmp_path / "narrow", collisions=False).checkpoint()
    with pytest.raises(ValueError, match=r"another task_config \(collisions: False there, True here\)"):
        _build(tmp_path, "mates", "ippo", "vmas/navigation", f"solo.checkpoint={checkpoint}")


@pytest.mark.parametrize("algorithm,task", [("ippo", "vmas/navigation"), ("isac", "vmas/navigation"), ("ippo", "pogema/lifelong")])
def test_random_policy_acts_uniformly_even_deterministically(tmp_path, algorithm, task):
    experiment = _build(tmp_path, "random", algorithm, task)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        actions = experiment.test_env.rollout(20, experiment.policy)["agents", "action"]
    spec = experiment.action_spec["agents", "action"]
    if task.startswith("pogema"):
        counts = torch.bincount(actions.flatten(), minlength=5)
        assert (counts > 0.1 * actions.numel()).all(), counts  # every action, about 1/5 each
    else:
        low, high = spec.space.low, spec.space.high
        assert ((actions >= low) & (actions <= high)).all()
        # uniform on [low, high]: mean in the middle, variance (high - low)^2 / 12
        middle, variance = (low + high) / 2, (high - low) ** 2 / 12
        assert torch.allclose(actions.mean((0, 1, 2)), middle, atol=0.1 * (high - low).max())
        assert torch.allclose(actions.var((0, 1, 2)), variance, rtol=0.25)
    assert sum(p.numel() for p in experiment.policy.parameters()) == 0


def test_frozen_random_backbone_is_seeded_and_never_trained_from_solo(tmp_path):
    first = _build(tmp_path, "frozen_random", "ippo", "vmas/navigation")
    again = _build(tmp_path, "frozen_random", "ippo", "vmas/navigation")
    other = _build(tmp_path, "frozen_random", "ippo", "vmas/navigation", "seed=1")

    def backbone(experiment):
        return {n: p for n, p in experiment.losses["agents"].named_parameters() if ".backbone." in n}

    assert experiment_parameter_counts(first)["agents"].trainable == 5_029  # as MATES
    assert first.model_config.checkpoint is None and first.critic_model_config.checkpoint is None
    for name, param in backbone(first).items():
        assert torch.equal(param, backbone(again)[name]), name  # same seed, same network
    assert not all(torch.equal(p, backbone(other)[n]) for n, p in backbone(first).items())
