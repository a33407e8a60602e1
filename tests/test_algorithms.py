"""MATES under every BenchMARL algorithm with a decentralised actor (``algorithms/variants.py``),
at CI size on Navigation (continuous, or discrete for the Q-value algorithms): what trains,
what is frozen (the solo policy, the solo critic and every target copy, bit for bit), the
counts, where the critic comes from, which setting sets each learning rate. The default
suite trains MATES under each algorithm; ``-m slow`` every method under each."""
import pytest
import torch

from benchmarl.models.mlp import Mlp

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.algorithms.common import MatesAlgorithm
from benchmarl_mates.losses import CENTRALISED_CRITIC, DESCRIPTIONS, SOLO_CRITIC
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.methods import METHODS, model_level_methods
from benchmarl_mates.models.roles import ADAPTER, FROZEN, SoloBackedConfig, VALUE_HEAD
from conftest import assert_built_without_running_anything, assert_roles_applied, solo_tensors

#: every algorithm, each on its CI task
NEW = {
    "ippo": [], "isac": [], "mappo": [], "masac": [], "maddpg": [], "iddpg": [],
    "iql": ["experiment.prefer_continuous_actions=false"],
    "vdn": ["experiment.prefer_continuous_actions=false"],
    "qmix": ["experiment.prefer_continuous_actions=false"],
}
D = 18  # Navigation's features per agent


def _adapter(n):
    """``Linear(n, 64) -> Tanh -> Linear(64, n)``."""
    return 129 * n + 64


def _build(folder, algorithm, model, *extra):
    return experiment_from_overrides([f"algorithm={algorithm}", f"model={model}", "task=vmas/navigation",
                                      "experiment=ci", f"experiment.save_folder={folder}", *NEW.get(algorithm, []), *extra])


def _policy(loss, algorithm):
    return getattr(loss, DESCRIPTIONS[algorithm].policy.params).flatten_keys(".")


@pytest.fixture(scope="module")
def classic(tmp_path_factory):
    """Per algorithm: BenchMARL's own networks, (policy count, count of the rest: critic or mixer)."""
    folder = tmp_path_factory.mktemp("classic")

    def counts(algorithm):
        loss = _build(folder, algorithm, "layers/mlp").losses["agents"]
        policy = sum(p.numel() for p in _policy(loss, algorithm).values())
        rest = sum(p.numel() for n, p in loss.named_parameters() if not n.endswith("log_alpha"))
        return policy, rest - policy

    return counts


GRID = [(a, m) for a in NEW for m in model_level_methods() if a in METHODS[m].algorithms]


@pytest.mark.parametrize("algorithm,method", [
    pytest.param(a, m, marks=() if m == "mates" else pytest.mark.slow) for a, m in GRID
])
def test_every_method_under_every_algorithm_trains_what_it_should(tmp_path, classic, algorithm, method, capsys,
                                                                  monkeypatch):
    description = DESCRIPTIONS[algorithm]
    experiment = _build(tmp_path, algorithm, method)
    printed = capsys.readouterr().out
    assert isinstance(experiment.algorithm, MatesAlgorithm)
    assert_built_without_running_anything(experiment, monkeypatch)
    loss = experiment.losses["agents"]
    declared = assert_roles_applied(loss, benchmarl_own=description.critic != SOLO_CRITIC)
    counts = experiment_parameter_counts(experiment)["agents"]
    assert f"trainable {counts.trainable:,} of {counts.total:,}" in printed
    policy_trains = any(p.requires_grad for p in _policy(loss, algorithm).values())
    # what no model of this package declares is BenchMARL's own critic or mixer, trained from
    # scratch while the policy trains (never anything of a solo network)
    own = {n: p for n, p in loss.named_parameters() if n not in declared and "log_alpha" not in n}
    assert all(p.requires_grad == policy_trains for p in own.values())
    if description.critic == CENTRALISED_CRITIC:
        critic = loss.critic_network if algorithm == "mappo" else getattr(loss, "qvalue_network", None) or loss.value_network
        assert any(isinstance(m, Mlp) for m in critic.modules()) and not isinstance(experiment.critic_model_config, SoloBackedConfig)
    assert sum(p.numel() for p in own.values()) == (classic(algorithm)[1] if description.critic != SOLO_CRITIC else 0)
    if method == "mates":
        heads = {"ippo": 257, "iddpg": 257, "isac": 2 * 257}
        # the critic's adapters: IPPO's on the observation, IDDPG's one and ISAC's two on (o, a);
        # a Q-value policy trains its adapter alone (its last layer is the solo policy's own)
        critic_adapters = {"ippo": _adapter(D), "iddpg": _adapter(D + 2), "isac": 2 * _adapter(D + 2)}
        adapters = _adapter(D) + critic_adapters.get(algorithm, 0)
        assert counts.parts[ADAPTER] == adapters and counts.parts.get(VALUE_HEAD, 0) == heads.get(algorithm, 0)
        assert counts.trainable == adapters + heads.get(algorithm, 0) + classic(algorithm)[1] * (description.critic != SOLO_CRITIC) + (
            1 if algorithm in ("isac", "masac") else 0)
    assert ("solo phase" in printed) == (method in {"mates", "mates_nh", "solo", "solo_visible", "finetune"})
    if "solo phase" in printed:
        assert f"solo phase: {description.solo} on the single-agent counterpart" in printed or "solo phase reused" in printed

    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    targets = {n: b.clone() for n, b in loss.named_buffers() if n.startswith("target_")}
    experiment.run()
    params = dict(loss.named_parameters())
    for name, param in params.items():
        if param.requires_grad and "log_alpha" not in name:
            assert not torch.equal(param, before[name]), f"{name} did not train: no gradient reached it"
        elif not param.requires_grad:
            assert torch.equal(param, before[name]), f"frozen {name} changed"
    in_optimizers = {id(p) for o in experiment.optimizers["agents"].values() for g in o.param_groups for p in g["params"]}
    assert in_optimizers == {id(p) for p in params.values() if p.requires_grad}
    # the frozen solo policy is the solo checkpoint's, bit for bit, where training reads it
    frozen = [(n, p) for n, p in _policy(loss, algorithm).items() if declared.get(f"{description.policy.params}.{n}") == FROZEN]
    assert bool(frozen) == (method in {"mates", "mates_nh", "solo", "solo_visible", "frozen_random"})
    checkpoint = getattr(experiment.model_config, "checkpoint", None)
    if frozen and checkpoint is not None:
        solo = solo_tensors(checkpoint, "actor") or solo_tensors(checkpoint, "value") or solo_tensors(checkpoint, "local_value")
        for name, param in frozen:
            (value,) = [v for k, v in solo.items() if k.endswith(name[name.index("mlp."):])]
            assert torch.equal(param, value), name
    # the frozen solo critic is the solo checkpoint's too (ISAC's: each Q-slot its own solo Q-network)
    critic_params = {"ippo": "critic_network_params", "isac": "qvalue_network_params", "iddpg": "value_network_params"}
    if algorithm in critic_params and method in {"mates", "mates_nh", "solo", "solo_visible"}:
        solo_critic = solo_tensors(checkpoint, critic_params[algorithm].split("_network")[0])
        frozen_critic = [(n, p) for n, p in getattr(loss, critic_params[algorithm]).flatten_keys(".").items()
                         if declared.get(f"{critic_params[algorithm]}.{n}") == FROZEN]
        assert frozen_critic
        for name, param in frozen_critic:
            (value,) = [v for k, v in solo_critic.items() if k.endswith(name[name.index("mlp."):])]
            assert torch.equal(param, value), name
    # every target copy of a frozen tensor is bit-equal to it and to itself before training
    frozen_names = {n for n, p in params.items() if not p.requires_grad}
    for name, target in targets.items():
        online = name[len("target_"):]
        if online in frozen_names:
            after = dict(loss.named_buffers())[name]
            assert torch.equal(after, targets[name]) and torch.equal(after, params[online]), name


def test_mates_under_isac_with_discrete_actions_keeps_the_solo_q_networks_one_value_per_action(tmp_path, capsys):
    # discrete SAC's Q-network reads o alone and writes Q(o, .), one value per action: still
    # the solo Q-networks (it was refused as "a state-value network" before)
    experiment = _build(tmp_path, "isac", "mates", "experiment.prefer_continuous_actions=false")
    assert "solo phase" in capsys.readouterr().out
    loss = experiment.losses["agents"]
    assert_roles_applied(loss)
    counts = experiment_parameter_counts(experiment)["agents"]
    actions = 9  # Navigation's discrete actions
    assert counts.parts[ADAPTER] == 3 * _adapter(D)  # the actor's and each Q-network's, on o alone
    assert counts.parts[VALUE_HEAD] == 2 * (256 * actions + actions)
    assert counts.trainable == counts.parts[ADAPTER] + counts.parts[VALUE_HEAD] + 1  # + log_alpha
    solo = solo_tensors(experiment.model_config.checkpoint, "qvalue")
    frozen = {n: p for n, p in loss.qvalue_network_params.flatten_keys(".").items() if not p.requires_grad}
    assert frozen
    for name, param in frozen.items():
        (value,) = [v for k, v in solo.items() if k.endswith(name[name.index("mlp."):])]
        assert torch.equal(param, value), name


def test_a_q_value_policy_never_trains_its_solo_layers_unless_asked_and_then_says_so(tmp_path, capsys):
    from benchmarl_mates.compose import compose_config

    def head(algorithm, method):
        return compose_config([f"algorithm={algorithm}", f"model={method}", "task=vmas/navigation"]).model.train_head

    # the policy's own last layer is the single-agent policy's: MATES trains the adapter alone
    assert not any(head(a, "mates") for a in ("iql", "vdn", "qmix", "ippo", "mappo"))
    experiment = _build(tmp_path, "iql", "mates", "model.train_head=true")
    assert ("model.train_head=true under iql: the policy is the Q-network, so its last layer, the single-agent "
            "policy's own, trains: partial fine-tuning") in capsys.readouterr().out
    counts = experiment_parameter_counts(experiment)["agents"]
    assert counts.parts[VALUE_HEAD] == 256 * 9 + 9 and counts.trainable == _adapter(D) + 256 * 9 + 9


@pytest.mark.parametrize("algorithm,why", [
    *((a, r"the critic is BenchMARL's centralised one, trained from scratch") for a in ("mappo", "masac", "maddpg")),
    *((a, r"the policy is the Q-network, whose last layer is the single-agent policy's own, which MATES never "
          r"trains: MATES there trains the adapter alone") for a in ("iql", "vdn", "qmix")),
])
def test_mates_nh_is_refused_where_it_would_be_mates_or_mean_nothing(tmp_path, algorithm, why):
    with pytest.raises(ValueError, match=rf"model=mates_nh does not run under algorithm={algorithm}: MATES-NH differs "
                                         rf"from MATES only in the solo critic's value head.*{why}.*use model=mates"):
        _build(tmp_path, algorithm, "mates_nh")


#: every learning-rate setting, each a value of its own so that the test tells them apart
RATES = {"model.lr": 1.1e-4, "critic_model.lr": 2.2e-4, "algorithm.alpha_lr": 3.3e-4, "algorithm.mixer_lr": 4.4e-4}


@pytest.mark.parametrize("algorithm", list(NEW))
def test_each_learning_rate_setting_reaches_the_tensors_it_names(tmp_path, algorithm, capsys):
    description = DESCRIPTIONS[algorithm]
    given = {k: v for k, v in RATES.items() if k == "model.lr" or (k == "critic_model.lr" and description.critic_loss)
             or (k == "algorithm.alpha_lr" and algorithm in ("isac", "masac")) or (k == "algorithm.mixer_lr" and algorithm == "qmix")}
    experiment = _build(tmp_path, algorithm, "mates", *(f"{k}={v}" for k, v in given.items()))
    printed = capsys.readouterr().out
    loss, optimizers = experiment.losses["agents"], experiment.optimizers["agents"]
    rate_of = {id(p): (g["lr"], g["setting"]) for o in optimizers.values() for g in o.param_groups for p in g["params"]}
    policy = {id(p) for p in _policy(loss, algorithm).values() if p.requires_grad}
    critic = {id(p) for name in ("critic_network_params", "qvalue_network_params", "value_network_params")
              if description.critic_loss and getattr(loss, name, None) is not None
              for p in getattr(loss, name).values(True, True) if p.requires_grad}
    expected = {**{i: "model.lr" for i in policy}, **{i: "critic_model.lr" for i in critic}}
    if algorithm in ("isac", "masac"):
        expected[id(loss.log_alpha)] = "algorithm.alpha_lr"
    for i in {id(p) for p in loss.parameters() if p.requires_grad} - set(expected):
        assert algorithm == "qmix"  # what no network of the policy holds is QMIX's mixer
        expected[i] = "algorithm.mixer_lr"
    assert set(rate_of) == set(expected) and policy
    for i, setting in expected.items():
        assert rate_of[i] == (given[setting], setting), (setting, rate_of[i])
    # the set-up line names each optimizer's groups with their rate and setting
    for setting, value in given.items():
        assert f"at {value:g} ({setting})" in printed
    # an unset rate is experiment.lr, and says so
    default = _build(tmp_path, algorithm, "mates")
    assert {g["lr"] for o in default.optimizers["agents"].values() for g in o.param_groups} == {default.config.lr}
    assert "(model.lr unset: experiment.lr)" in capsys.readouterr().out


@pytest.mark.parametrize("batch,warmup", [(600, 600), (400, 800)])
def test_the_critic_warm_up_holds_the_actor_under_a_centralised_critic(tmp_path, batch, warmup):
    """Warm-up of whole batches (600 of 1,200 frames: one of two; 800 in batches of 400: two
    of three): the actor is held through those batches' updates while the critic trains, and
    trains in the next. Counted in batches: VMAS collects 402 frames for a batch of 400."""
    from benchmarl.experiment.callback import Callback

    experiment = _build(tmp_path, "mappo", "mates", f"algorithm.critic_warmup_frames={warmup}",
                        f"experiment.on_policy_collected_frames_per_batch={batch}", "experiment.evaluation_interval=1200")
    loss = experiment.losses["agents"]
    actor = {n: p.detach().clone() for n, p in _policy(loss, "mappo").items() if p.requires_grad}
    critic = {n: p.detach().clone() for n, p in loss.critic_network_params.flatten_keys(".").items()}
    seen = {}

    class AfterEachBatch(Callback):
        def on_train_end(self, training_td, group):
            policy, value = _policy(loss, "mappo"), loss.critic_network_params.flatten_keys(".")
            seen[experiment.n_iters_performed] = (all(torch.equal(policy[n], p) for n, p in actor.items()),
                                                  any(not torch.equal(value[n], p) for n, p in critic.items()))

    watcher = AfterEachBatch()
    watcher.experiment = experiment
    experiment.callbacks = [*experiment.callbacks, watcher]
    experiment.run()
    held = warmup // batch
    assert len(seen) == 1200 // batch
    assert all(seen[k] == (True, True) for k in range(held))  # held; the critic trained
    assert seen[held][0] is False  # past the warm-up the actor trains


@pytest.mark.parametrize("method", ["pegmarl", "r2bc"])
def test_the_expert_guided_baselines_stay_with_ippo_and_isac(tmp_path, method):
    with pytest.raises(ValueError, match=rf"model={method} does not run under algorithm=mappo: .* baseline under IPPO "
                                         r"and ISAC only\. It runs under algorithm=ippo\|isac"):
        _build(tmp_path, "mappo", method)


def test_the_solo_phase_of_a_centralised_algorithm_is_the_independent_ones(tmp_path):
    """MAPPO's solo phase is IPPO's run with one agent: the same cache entry (and MADDPG's IDDPG's)."""
    for independent, centralised in (("ippo", "mappo"), ("iddpg", "maddpg")):
        solo = _build(tmp_path, independent, "mates").model_config.checkpoint
        assert _build(tmp_path, centralised, "mates").model_config.checkpoint == solo


@pytest.mark.parametrize("algorithm", ["iddpg", "iql"])
def test_the_random_policy_acts_uniformly_under_a_deterministic_actor_and_a_q_value_policy(tmp_path, algorithm):
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    experiment = _build(tmp_path, algorithm, "random")
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        actions = experiment.test_env.rollout(20, experiment.policy)["agents", "action"]
    spec = experiment.action_spec["agents", "action"]
    if algorithm == "iql":
        counts = torch.bincount(actions.flatten(), minlength=9)
        assert (counts > 0.05 * actions.numel()).all(), counts  # every one of the 9 actions, about 1/9 each
    else:  # DDPG's param through its tanh mapping: uniform on [low, high] in every action dim
        low, high = spec.space.low, spec.space.high
        assert torch.allclose(actions.mean((0, 1, 2)), (low + high) / 2, atol=0.1 * (high - low).max())
        assert torch.allclose(actions.var((0, 1, 2)), (high - low) ** 2 / 12, rtol=0.25)

