"""The paper's Solo sees no neighbours (Sec. V-D): ``model=solo`` shows the frozen solo
network N_i as the single-agent counterpart shows it, read from the counterpart;
``model=solo_visible`` passes the real N_i; ``model.adapter_init=solo_view`` starts MATES
exactly as that Solo, for the actor, the critic and ISAC's Q-networks."""
import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl_mates.tasks.solo_view import read_solo_view
from test_methods import _build

#: task -> (N_i positions, the counterpart's value there)
EMPTY = {
    "vmas/navigation": (12, {0.0}),  # range - distance: 0 is nothing in range
    "vmas/discovery_lidar": (12, {0.35}),  # the raw distance: lidar_range is nothing in range
}


def _view(experiment):
    view = experiment.model_config.solo_view
    return torch.tensor(view["neighbours"]), torch.tensor(view["fill"])


@pytest.mark.parametrize("task", list(EMPTY))
def test_solo_shows_the_counterparts_empty_neighbour_view(tmp_path, task):
    experiment = _build(tmp_path, "solo", "ippo", task)
    neighbours, fill = _view(experiment)
    count, values = EMPTY[task]
    assert int(neighbours.sum()) == count and neighbours[-count:].all()  # the agent lidar, last
    assert fill[neighbours].unique().tolist() == pytest.approx(sorted(values))
    assert experiment.critic_model_config.solo_view == experiment.model_config.solo_view
    assert _build(tmp_path, "solo_visible", "ippo", task).model_config.solo_view is None


def test_pogema_solo_view_is_the_agent_alone(tmp_path):
    experiment = _build(tmp_path, "solo", "ippo", "pogema/lifelong")
    neighbours, fill = _view(experiment)
    assert neighbours[1].all() and not neighbours[0].any()  # channel 1: the agents
    centre = torch.zeros(11, 11)
    centre[5, 5] = 1.0
    assert torch.equal(fill[1], centre)


def _observations(experiment, steps=8):
    """Observations of a short rollout, with N_i set to random readings (a few steps of a
    small team may have nobody in range)."""
    rollout = experiment.test_env.rollout(steps).select(("agents", "observation"), ("agents", "action"))
    neighbours, _ = _view(experiment)
    observation = rollout["agents", "observation"]
    observation[..., neighbours] = torch.rand_like(observation[..., neighbours]).round()
    return rollout


def _actions(experiment, observations):
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        out = experiment.group_policies["agents"](observations.exclude(("agents", "action")).clone())
    return out["agents", "action"]


def _values(experiment, observations, algorithm):
    loss = experiment.losses["agents"]
    if algorithm == "ippo":
        return [loss.critic_network(observations.clone())["agents", "state_value"]]
    values = []
    for slot in range(loss.num_qvalue_nets):
        with loss.qvalue_network_params[slot].to_module(loss.qvalue_network):
            values.append(loss.qvalue_network(observations.clone())["agents", "state_action_value"].detach())
    return values


def test_solo_actions_do_not_depend_on_the_neighbours(tmp_path):
    solo = _build(tmp_path, "solo", "ippo", "vmas/navigation")
    visible = _build(tmp_path, "solo_visible", "ippo", "vmas/navigation")
    observations = _observations(solo)
    moved = observations.clone()
    moved["agents", "observation"][..., 6:] += 0.5
    assert torch.equal(_actions(solo, observations), _actions(solo, moved))
    assert not torch.equal(_actions(visible, observations), _actions(visible, moved))


@pytest.mark.parametrize(
    "algorithm,task", [("ippo", "vmas/navigation"), ("isac", "vmas/navigation"), ("ippo", "pogema/lifelong")]
)
def test_solo_view_adapter_starts_as_the_papers_solo(tmp_path, algorithm, task):
    solo = _build(tmp_path, "solo", algorithm, task)
    mates = _build(tmp_path, "mates", algorithm, task, "model.adapter_init=solo_view")
    identity = _build(tmp_path, "mates", algorithm, task)
    assert mates.model_config.checkpoint == solo.model_config.checkpoint
    observations = _observations(solo)
    assert torch.equal(_actions(mates, observations), _actions(solo, observations))
    assert not torch.equal(_actions(identity, observations), _actions(solo, observations))
    for ours, theirs in zip(_values(mates, observations, algorithm), _values(solo, observations, algorithm)):
        assert torch.equal(ours, theirs)
    trainable = [p for p in mates.losses["agents"].parameters() if p.requires_grad]
    assert trainable and sum(p.numel() for p in trainable) == sum(
        p.numel() for p in identity.losses["agents"].parameters() if p.requires_grad
    )  # Table I unchanged: the solo view has no parameters


def test_a_counterpart_whose_neighbour_view_changes_is_refused(tmp_path, monkeypatch):
    from benchmarl_mates.tasks import vmas

    experiment = _build(tmp_path, "solo", "ippo", "vmas/navigation")
    # one position off: N_i taken to start at the relative goal's second number, which the agent's own task moves
    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.arange(shape[-1]) >= start - 1)
    with pytest.raises(ValueError, match=r"counterpart's N_i is not constant over 100-step episodes \(it changes at 1 of "
                                         r"its 13 positions: 5\).* model=solo_visible"):
        read_solo_view(experiment.task, "agents", "observation", (18,), True)
    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.ones(shape, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"TaskProfile.neighbours marks every feature as N_i, so the solo policy would read nothing"):
        read_solo_view(experiment.task, "agents", "observation", (18,), True)
