"""A frozen solo policy trained outside BenchMARL (``solo.policy``, ``solo.critic``): a plain
torch loop on VMAS's one-agent Navigation trains it, MATES trains its adapter on top, and the
policy stays frozen: out of every optimizer, bit-equal after training."""
import textwrap

import pytest
import torch
from torch import nn

from benchmarl_mates.compose import experiment_from_overrides
from conftest import ci_overrides


def _goal_seeking_labels(observation: torch.Tensor) -> torch.Tensor:
    """Loc towards the goal (features 4-5: the goal relative to the agent), a small scale."""
    loc = (3 * observation[..., 4:6]).clamp(-1, 1)
    return torch.cat([loc, torch.full_like(loc, -2.0)], dim=-1)


@pytest.fixture(scope="module")
def outside(tmp_path_factory):
    """An actor (18 -> 64 -> 4: loc and scale parameters) and a critic (18 -> 64 -> 1) trained
    by a plain torch loop on VMAS Navigation with one agent, no BenchMARL in sight: the actor
    imitates going to the goal, the critic regresses the negative distance to it. Saved as
    TorchScript files and as a factory module ``outside_policies``."""
    import vmas

    folder = tmp_path_factory.mktemp("outside")
    env = vmas.make_env("navigation", num_envs=32, n_agents=1, continuous_actions=True, seed=0)
    seen = []
    observation = env.reset()[0]
    for _ in range(40):
        seen.append(observation)
        observation = env.step([torch.rand(32, 2) * 2 - 1])[0][0]
    observations = torch.cat(seen)
    torch.manual_seed(0)
    actor = nn.Sequential(nn.Linear(18, 64), nn.Tanh(), nn.Linear(64, 4))
    critic = nn.Sequential(nn.Linear(18, 64), nn.Tanh(), nn.Linear(64, 1))
    optimizer = torch.optim.Adam([*actor.parameters(), *critic.parameters()], lr=3e-3)
    targets = _goal_seeking_labels(observations), -observations[:, 4:6].norm(dim=-1, keepdim=True)
    first = None
    for _ in range(300):
        loss = ((actor(observations) - targets[0]) ** 2).mean() + ((critic(observations) - targets[1]) ** 2).mean()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        first = first if first is not None else float(loss)
    assert float(loss) < 0.2 * first  # it learned something
    torch.jit.save(torch.jit.script(actor), folder / "actor.pt")
    torch.jit.save(torch.jit.script(critic), folder / "critic.pt")
    torch.save({"actor": actor.state_dict(), "critic": critic.state_dict()}, folder / "weights.pt")
    (folder / "outside_policies.py").write_text(textwrap.dedent(f'''
        import torch
        from torch import nn

        def _load(name, out):
            network = nn.Sequential(nn.Linear(18, 64), nn.Tanh(), nn.Linear(64, out))
            network.load_state_dict(torch.load({str(folder / "weights.pt")!r}, weights_only=True)[name])
            return network

        def actor():
            return _load("actor", 4)

        def critic():
            return _load("critic", 1)

        def too_wide():
            return nn.Linear(18, 9)
    '''))
    return folder


def _frozen_and_out_of_the_optimizers(experiment, prefix):
    """The outside networks' parameters but the critic's last layer (MATES' value head)."""
    params = dict(experiment.losses["agents"].named_parameters())
    frozen = {k: v for k, v in params.items() if prefix in k and not (k.startswith("critic") and f"{prefix}2." in k)}
    assert frozen and not any(v.requires_grad for v in frozen.values())
    optimised = {id(p) for optimizer in experiment.optimizers["agents"].values()
                 for group in optimizer.param_groups for p in group["params"]}
    assert not any(id(v) in optimised for v in frozen.values())
    return {k: v.detach().clone() for k, v in frozen.items()}


def test_a_factory_policy_and_critic_stay_frozen_while_the_adapters_train(tmp_path, outside, monkeypatch, capsys):
    monkeypatch.syspath_prepend(str(outside))
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "solo.policy=outside_policies:actor",
                                                        "solo.critic=outside_policies:critic"))
    out = capsys.readouterr().out
    assert "solo phase" not in out  # nothing of BenchMARL is trained first
    assert "adapter 4,772, frozen 2,692, value_head 65" in out  # of the two networks 1,476 + 1,281: the critic head trains
    before = _frozen_and_out_of_the_optimizers(experiment, "backbone.model.module.")
    weights = torch.load(outside / "weights.pt", weights_only=True)
    first = next(k for k in before if k.startswith("actor_network_params") and k.endswith("module.0.weight"))
    assert torch.equal(before[first].reshape(64, 18), weights["actor"]["0.weight"])  # the outside weights, as trained
    experiment.run()
    after = dict(experiment.losses["agents"].named_parameters())
    assert all(torch.equal(after[k], v) for k, v in before.items())
    adapter = [v for k, v in after.items() if ".adapter." in k]
    assert adapter and all(v.requires_grad for v in adapter)


def test_a_torchscript_policy_runs_frozen_with_a_critic_trained_from_scratch(tmp_path, outside, capsys):
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.policy={outside / 'actor.pt'}"))
    out = capsys.readouterr().out
    assert "came without a critic (solo.critic unset): the critic is BenchMARL's MLP (layers/mlp), trained from scratch" in out
    assert "a TorchScript module of 1,476 parameters (held in the run's checkpoint)" in out
    assert "adapter 2,386, frozen 1,476, network 70,913" in out  # the script's weights counted, as frozen
    # the script's own tensors, reachable: in the loss's parameters (so in its checkpoint), out of every optimizer
    before = _frozen_and_out_of_the_optimizers(experiment, "backbone.model.module.")
    scripted = torch.jit.load(str(outside / "actor.pt"))
    for name, value in scripted.named_parameters():
        (have,) = [v for k, v in before.items() if k.endswith(f"module.{name}")]
        assert torch.equal(have.reshape(value.shape), value)
    experiment.run()
    after = dict(experiment.losses["agents"].named_parameters())
    assert all(torch.equal(after[k], v) for k, v in before.items())
    assert experiment.total_frames == 1200
    (checkpoint,) = (tmp_path).rglob("checkpoint_1200.pt")
    saved = torch.load(checkpoint, map_location="cpu", weights_only=True)["loss_agents"]
    assert all(torch.equal(saved[k], v) for k, v in before.items())


@pytest.mark.parametrize("setting, message", [
    ("solo.policy=outside_policies:too_wide", r"solo.policy=outside_policies:too_wide maps an input of shape \[1, 18\] to \[1, 9\], "
                                             r"but here BenchMARL's network gives \[1, 4\] \(a loc and a scale parameter per action"),
    ("solo.policy=outside_policies:nowhere", r"solo.policy=outside_policies:nowhere: AttributeError: .*package.module:function"),
    ("solo.policy=/nowhere/actor.pt", r"solo.policy=/nowhere/actor.pt: no such file; give a TorchScript file"),
    ("solo.policy=/tmp", r"solo.policy=/tmp: a folder, not a file; give a TorchScript file"),
    ("solo.critic=outside_policies:critic", r"solo.critic=outside_policies:critic without solo.policy"),
])
def test_an_outside_policy_that_cannot_serve_is_refused_with_its_setting(tmp_path, outside, monkeypatch, setting, message):
    monkeypatch.syspath_prepend(str(outside))
    with pytest.raises(ValueError, match=message):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", setting))


def test_a_torchscript_critic_cannot_train_its_head_and_says_what_can(tmp_path, outside):
    with pytest.raises(ValueError, match=r"is a TorchScript module, which computes with its own references to its weights, "
                                         r"so its last layer .* factory package.module:function"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.policy={outside / 'actor.pt'}",
                                               f"solo.critic={outside / 'critic.pt'}"))


def test_a_torchscript_policy_cannot_be_fine_tuned_and_says_what_can(tmp_path, outside):
    with pytest.raises(ValueError, match=r"actor.pt is a TorchScript module, .* so it cannot train: give it as a factory "
                                         r".* or use model=mates"):
        experiment_from_overrides(ci_overrides(tmp_path, "finetune", "vmas/navigation", f"solo.policy={outside / 'actor.pt'}"))


COUNTING = '''
import torch
from torch import nn

#: forward calls of every Counting module (the loss's copies included), by the mode they ran in
CALLS = {"train": 0, "eval": 0}


class Counting(nn.Module):
    """An outside network with batch statistics and dropout: a frozen one must run in eval mode."""

    def __init__(self, out):
        super().__init__()
        torch.manual_seed(out)
        self.net = nn.Sequential(nn.Linear(18, 32), nn.BatchNorm1d(32), nn.Dropout(0.5), nn.Tanh(), nn.Linear(32, out))

    def forward(self, x):
        CALLS["train" if self.training else "eval"] += 1
        return self.net(x)


def actor():
    return Counting(4)


def critic():
    return Counting(1)
'''


def test_a_frozen_outside_network_runs_in_eval_mode_and_its_buffers_stay(tmp_path, monkeypatch):
    """A user's BatchNorm and Dropout: MATES never runs the frozen module in training mode (no
    dropout, no batch statistics), whatever BenchMARL switches on the policy around it, and
    its buffers (BatchNorm's running mean and variance) are bit-equal after training."""
    (tmp_path / "counting_policies.py").write_text(COUNTING)
    monkeypatch.syspath_prepend(str(tmp_path))
    import counting_policies

    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates_nh", "vmas/navigation",
                                                        "solo.policy=counting_policies:actor",
                                                        "solo.critic=counting_policies:critic"))
    experiment.policy.train()  # what a caller may switch on the policy: the frozen module stays in eval mode
    loss = experiment.losses["agents"]
    buffers = {k: v.clone() for k, v in loss.named_buffers() if "backbone.model.module." in k}
    assert any(k.endswith("running_mean") for k in buffers) and any(k.endswith("running_var") for k in buffers)
    experiment.run()
    assert counting_policies.CALLS["train"] == 0 and counting_policies.CALLS["eval"] > 0, counting_policies.CALLS
    after = dict(loss.named_buffers())
    assert all(torch.equal(after[k], v) for k, v in buffers.items())
    monkeypatch.delitem(__import__("sys").modules, "counting_policies")


def test_a_policy_without_its_critic_keeps_the_critics_learning_rate(tmp_path, outside, capsys):
    """The critic that replaces the solo critic (BenchMARL's MLP from scratch) is a new config
    at the rate the critic was given, not BenchMARL's yaml with critic_model.lr dropped."""
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.policy={outside / 'actor.pt'}",
                                                        "model.lr=1e-3", "critic_model.lr=2e-3"))
    assert "trained from scratch at critic_model.lr=0.002" in capsys.readouterr().out
    rates = {name: {group["lr"] for group in optimizer.param_groups}
             for name, optimizer in experiment.optimizers["agents"].items()}
    assert rates["loss_critic"] == {2e-3} and rates["loss_objective"] == {1e-3}


def test_mates_nh_without_the_policys_critic_is_refused_as_mates_under_another_name(tmp_path, outside):
    with pytest.raises(ValueError, match=r"without solo.critic: the critic is BenchMARL's MLP from scratch, so MATES-NH .* "
                                         r"would be MATES\. Give the policy's critic \(solo.critic=...\), or use model=mates"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates_nh", "vmas/navigation", f"solo.policy={outside / 'actor.pt'}"))
