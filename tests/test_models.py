"""Adapter and frozen backbone: gradients, identity initialisation, shapes."""
import pytest
import torch

from benchmarl_mates.models.mates_mlp import MatesMlp


def _rollout(experiment, steps=4):
    return experiment.test_env.rollout(steps, experiment.policy)


def test_gradients_reach_the_adapters_through_the_frozen_backbone(build):
    # plain: with the default identity adapter the zeroed last layer holds back the first
    # layer's gradient at step 0 (tested below)
    experiment = build("mates", "vmas/navigation", "model.adapter_init=plain")
    loss = experiment.losses["agents"]
    batch = _rollout(experiment)
    actor = loss.actor_network
    critic = loss.critic_network
    out = actor(batch.clone())
    value = critic(batch.clone())
    (out["agents", "loc"].sum() + value["agents", "state_value"].sum()).backward()
    for name, param in list(actor.named_parameters()) + list(critic.named_parameters()):
        if param.requires_grad:
            assert param.grad is not None and param.grad.abs().sum() > 0, name
        else:
            assert param.grad is None, name


def test_identity_adapter_starts_as_the_solo_policy(build):
    experiment = build("mates", "vmas/navigation", "model.adapter_init=identity")
    batch = _rollout(experiment)
    for module, key in (
        (experiment.losses["agents"].actor_network, ("agents", "logits")),
        (experiment.losses["agents"].critic_network, ("agents", "state_value")),
    ):
        mates = [m for m in module.modules() if isinstance(m, MatesMlp)]
        assert len(mates) == 1
        with torch.no_grad():
            adapted = mates[0](batch.clone())[key]
            solo = mates[0].backbone(batch.clone())[key]
        assert torch.equal(adapted, solo)


def test_the_default_adapter_is_the_identity_one(build):
    assert build().model_config.adapter_init == "identity"


def test_plain_adapter_is_not_the_identity(build):
    experiment = build("mates", "vmas/navigation", "model.adapter_init=plain")
    batch = _rollout(experiment)
    (mates,) = [m for m in experiment.policy.modules() if isinstance(m, MatesMlp)]
    with torch.no_grad():
        assert not torch.equal(mates(batch.clone())["agents", "logits"], mates.backbone(batch.clone())["agents", "logits"])


def test_raw_observation_is_left_in_the_batch(build):
    experiment = build()
    batch = _rollout(experiment)
    observation = batch["agents", "observation"].clone()
    experiment.policy(batch)
    assert torch.equal(batch["agents", "observation"], observation)
    assert batch["agents", "observation"].shape[-1] == 18


def test_adapter_learning_rate_is_a_config_option(build):
    experiment = build("mates", "vmas/navigation", "model.lr=0.003")
    for optimizer in experiment.optimizers["agents"].values():
        assert [group["lr"] for group in optimizer.param_groups] == [0.003]


def test_solo_baseline_trains_nothing(build):
    experiment = build("solo")
    assert experiment.optimizers["agents"] == {}
    assert all(not p.requires_grad for p in experiment.losses["agents"].parameters())


def test_navigation_metrics_are_task_metrics(build):
    from benchmarl_mates.metrics import held_out_metrics

    experiment = build("solo", "vmas/navigation", "task.n_agents=1")
    metrics = held_out_metrics(experiment, episodes=4, seed=3)
    assert {name: v.shape for name, v in metrics.items()} == {
        "steps_to_complete": (4,), "completion": (4,), "collisions": (4,)}
    assert set(metrics["completion"].tolist()) <= {0.0, 1.0}
    assert metrics["collisions"].eq(0).all()  # one agent cannot collide with another
    max_steps = experiment.task.config["max_steps"]
    assert (metrics["steps_to_complete"] <= max_steps).all() and (metrics["steps_to_complete"] >= 1).all()
    # an episode that did not complete counts max_steps (the paper's "steps to complete")
    assert (metrics["steps_to_complete"][metrics["completion"] == 0] == max_steps).all()


def test_truncated_episodes_are_not_completions(build):
    from benchmarl_mates.metrics import held_out_metrics

    # Five steps are too few for anyone to reach a goal: every episode is truncated.
    experiment = build("layers/mlp", "vmas/navigation", "task.max_steps=5")
    metrics = held_out_metrics(experiment, episodes=4, seed=3)
    assert metrics["completion"].eq(0).all()
    assert metrics["steps_to_complete"].eq(5).all()


def test_the_identity_adapter_trains_its_last_layer_first(build):
    experiment = build()
    actor = experiment.losses["agents"].actor_network
    actor(_rollout(experiment).clone())["agents", "loc"].sum().backward()
    grads = {n: p.grad for n, p in actor.named_parameters() if p.requires_grad}
    first, last = sorted(n for n in grads if n.endswith("weight"))
    assert grads[last].abs().sum() > 0  # the zeroed layer moves at once
    assert grads[first].abs().sum() == 0  # the first follows once the last is non-zero


def test_adapter_input_norm_standardises_what_the_adapter_reads(build):
    from benchmarl_mates.accounting import experiment_parameter_counts

    plain = build("mates", "vmas/navigation", "model.adapter_init=plain")
    normed = build("mates", "vmas/navigation", "model.adapter_init=plain", "model.adapter_input_norm=layer")
    assert experiment_parameter_counts(normed)["agents"] == experiment_parameter_counts(plain)["agents"]
    (mates,) = [m for m in normed.policy.modules() if isinstance(m, MatesMlp)]
    observation = _rollout(normed)["agents", "observation"]
    with torch.no_grad():
        adapted = mates.adapter(observation)
        standardised = (observation - observation.mean(-1, keepdim=True)) / torch.sqrt(
            observation.var(-1, unbiased=False, keepdim=True) + 1e-5
        )
        assert torch.allclose(adapted, mates.adapter.mlp(standardised), atol=1e-6)
        assert not torch.allclose(adapted, mates.adapter.mlp(observation), atol=1e-3)
        # so a per-sample scaling of the input does not change what C_phi outputs
        assert torch.allclose(mates.adapter(3 * observation), adapted, atol=1e-4)


def test_image_adapter_input_norm_is_per_sample_over_channels_and_cells():
    from benchmarl_mates.models.adapter import ConvObservationAdapter

    torch.manual_seed(0)
    normed = ConvObservationAdapter(2, 8, init="plain", device="cpu", input_norm="layer")
    raw = ConvObservationAdapter(2, 8, init="plain", device="cpu")
    raw.load_state_dict(normed.state_dict())  # the norm has no parameters: same tensors
    images = torch.rand(5, 4, 2, 11, 11) * 4  # (batch, agents, C, H, W)
    scales = torch.rand(5, 4, 1, 1, 1) + 0.5
    with torch.no_grad():
        assert torch.allclose(normed(images * scales), normed(images), atol=1e-4)
        assert not torch.allclose(raw(images * scales), raw(images), atol=1e-2)


def test_solo_algorithm_overrides_keep_the_solo_policy_of_the_plain_run(build):
    # an entropy bonus in the multi-agent phase only: the solo phase (and its cache entry)
    # is the one a run without the bonus uses
    plain = build()
    bonus = build("mates", "vmas/navigation", "algorithm.entropy_coef=0.01", "+solo.algorithm.entropy_coef=0.0")
    both = build("mates", "vmas/navigation", "algorithm.entropy_coef=0.01")
    assert bonus.algorithm.prerequisites["solo"] == plain.algorithm.prerequisites["solo"]
    assert both.algorithm.prerequisites["solo"] != plain.algorithm.prerequisites["solo"]
    assert bonus.losses["agents"].entropy_coeff.item() == pytest.approx(0.01)
