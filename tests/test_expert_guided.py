"""The expert-guided baselines: PegMARL (solo-expert demonstrations, two shared
discriminators, shaped native rewards) and R2BC (round-robin Classic MARL expert,
behaviour cloning), in every cell of the paper, at CI size."""
import csv

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.algorithms.r2bc import EXPERT_KEY, INIT_KEY, RoundRobinPolicy
from benchmarl_mates.checkpoints import CheckpointError
from benchmarl_mates.compose import experiment_from_overrides
from conftest import assert_built_without_running_anything
from test_methods import _build, CELLS


def _logged(folder, name):
    (path,) = folder.rglob(f"scalars/{name}.csv")
    with open(path) as f:
        return [float(row[1]) for row in csv.reader(f)]


#: the default suite trains each baseline on Navigation; ``-m slow`` in every cell
NAVIGATION_FIRST = [pytest.param(*c, marks=() if c[1] == "vmas/navigation" else pytest.mark.slow) for c in CELLS]


@pytest.mark.parametrize("algorithm,task", NAVIGATION_FIRST)
def test_pegmarl_cell(tmp_path, algorithm, task, capsys, monkeypatch):
    experiment = _build(tmp_path, "pegmarl", algorithm, task)
    printed = capsys.readouterr().out
    assert_built_without_running_anything(experiment, monkeypatch)
    assert "solo phase" in printed  # the demonstrations come from the solo expert MATES uses
    assert "PegMARL discriminators, shared by the agents: behaviour" in printed
    # the solo policy the demonstrations came from is the run's record, as MATES' solo checkpoint is
    assert set(experiment.algorithm.prerequisites) == {"solo"} and experiment.algorithm.prerequisites["solo"].endswith(".pt")
    classic = experiment_from_overrides(
        [f"algorithm={algorithm}", f"model={'layers/pogema_resnet' if task.startswith('pogema') else 'layers/mlp'}",
         f"task={task}", "experiment=ci", f"experiment.save_folder={tmp_path}", *CELLS[algorithm, task]]
    )
    assert experiment_parameter_counts(experiment)["agents"].trainable == experiment_parameter_counts(classic)["agents"].trainable
    algorithm_ = experiment.algorithm
    before = {n: p.detach().clone() for d in (algorithm_.behaviour, algorithm_.transition) for n, p in d.named_parameters(prefix=str(id(d)))}
    experiment.run()
    after = {n: p for d in (algorithm_.behaviour, algorithm_.transition) for n, p in d.named_parameters(prefix=str(id(d)))}
    assert all(not torch.equal(before[n], after[n]) for n in before)  # both discriminators trained
    shaping = _logged(tmp_path, "train_agents_pegmarl_shaping")
    assert shaping and all(s > 0 for s in shaping)  # -log(1 - D) > 0, gated by D_bar > 0
    for name in ("behaviour_loss", "transition_loss", "behaviour_expert_accuracy", "behaviour_agent_accuracy",
                 "transition_expert_accuracy", "transition_agent_accuracy", "native_reward"):
        assert _logged(tmp_path, f"train_agents_pegmarl_{name}"), name


def test_pegmarl_shapes_the_native_per_agent_reward(tmp_path):
    experiment = _build(tmp_path, "pegmarl", "ippo", "vmas/navigation")
    batch = experiment.test_env.rollout(5, experiment.policy, break_when_any_done=False).unsqueeze(0)
    native = batch["next", "agents", "reward"].clone()
    algorithm = experiment.algorithm
    shaped = algorithm.process_batch("agents", batch.clone())["next", "agents", "reward"]
    with torch.no_grad():
        b, t = algorithm._inputs(batch["agents", "observation"], batch["agents", "action"], batch["next", "agents", "observation"])
        d, d_bar = torch.sigmoid(algorithm.behaviour(b)), torch.sigmoid(algorithm.transition(t))
    expected = native - algorithm.settings.eta * d_bar * torch.log(1 - d)
    assert torch.allclose(shaped, expected, atol=1e-5)
    assert shaped.shape == native.shape and not torch.equal(shaped, native)  # per agent


@pytest.mark.parametrize("algorithm,task", NAVIGATION_FIRST)
def test_r2bc_cell(tmp_path, algorithm, task, capsys, monkeypatch):
    experiment = _build(tmp_path, "r2bc", algorithm, task)
    printed = capsys.readouterr().out
    assert_built_without_running_anything(experiment, monkeypatch)
    assert "R2BC expert (frozen)" in printed and "solo phase" not in printed
    loss = experiment.losses["agents"]
    assert list(experiment.optimizers["agents"]) == ["loss_bc"]  # no critic, no reward
    learner = {n: p.detach().clone() for n, p in loss.actor.named_parameters()}
    expert = experiment.algorithm.expert_policy("agents")
    expert_before = {n: p.detach().clone() for n, p in expert.named_parameters()}
    assert experiment_parameter_counts(experiment)["agents"].trainable == sum(p.numel() for p in learner.values())
    experiment.run()
    assert all(not torch.equal(p, learner[n]) for n, p in loss.actor.named_parameters())
    assert all(torch.equal(p, expert_before[n]) and not p.requires_grad for n, p in expert.named_parameters())
    n_agents = len(experiment.group_map["agents"])
    shares = [_logged(tmp_path, f"train_agents_r2bc_expert_share_agent_{i}") for i in range(n_agents)]
    assert sum(s[-1] for s in shares) == pytest.approx(1)
    # 6 environments, 2 batches of at least one episode each: the expert moves on by one
    # agent at every episode, so at least 7 agent indices (or the whole team) are labelled
    labelled = [sum(s[i] > 0 for s in shares) for i in range(2)]
    assert labelled[0] == min(n_agents, 6) and labelled[1] >= min(n_agents, 7)
    assert _logged(tmp_path, "train_agents_loss_bc")
    assert _logged(tmp_path, "train_agents_r2bc_" + ("agreement" if task.startswith("pogema") else "action_distance"))


def _policy(value):
    return TensorDictModule(lambda obs: torch.full((*obs.shape[:-1], 2), value, device=obs.device), in_keys=[("agents", "observation")], out_keys=[("agents", "action")])


def test_round_robin_cycles_one_expert_agent_per_episode():
    learner, expert = _policy(0.0), _policy(1.0)
    policy = RoundRobinPolicy(learner, expert, "agents", n_agents=3)
    controlled = []
    # two environments; env 0 starts episodes at steps 0, 2, 3; env 1 at step 0 only
    starts = [[True, True], [False, False], [True, False], [True, False]]
    for start in starts:
        td = TensorDict({"agents": TensorDict({"observation": torch.zeros(2, 3, 4)}, [2, 3]), INIT_KEY: torch.tensor(start).unsqueeze(-1)}, [2])
        with set_exploration_type(ExplorationType.RANDOM):
            out = policy(td)
        mask = out["agents", EXPERT_KEY].squeeze(-1)
        assert (mask.sum(-1) == 1).all()  # one expert agent per environment
        assert torch.equal(out["agents", "action"][..., 0], mask.float())  # its action is the expert's
        controlled.append(mask.float().argmax(-1).tolist())
    assert [c[0] for c in controlled] == [0, 0, 1, 2]  # env 0: next agent at every new episode
    assert [c[1] for c in controlled] == [1, 1, 1, 1]  # env 1: offset by its index, one episode
    with set_exploration_type(ExplorationType.DETERMINISTIC):  # evaluation: the learner alone
        assert not policy(td)["agents", "action"].any()


def test_round_robin_begins_its_count_anew_on_the_device_it_is_moved_to():
    policy = RoundRobinPolicy(_policy(0.0), _policy(1.0), "agents", n_agents=3)

    def step(device):
        agents = TensorDict({"observation": torch.zeros(2, 3, 4, device=device)}, [2, 3])
        td = TensorDict({"agents": agents, INIT_KEY: torch.ones(2, 1, dtype=torch.bool, device=device)}, [2])
        with set_exploration_type(ExplorationType.RANDOM):
            return policy(td)

    step("cpu")
    # its episode count is a plain attribute, which .to() leaves behind (it raised here before)
    assert step("meta")["agents", EXPERT_KEY].device.type == "meta"


@pytest.mark.slow  # 8 iterations of learning: the default suite's costliest test (README, "The slow suite")
def test_r2bc_learner_moves_toward_the_known_expert(tmp_path):
    experiment = _build(tmp_path, "r2bc", "ippo", "vmas/navigation", "experiment.max_n_frames=4800", "experiment.on_policy_n_minibatch_iters=4")
    experiment.run()
    losses = _logged(tmp_path, "train_agents_loss_bc")
    distance = _logged(tmp_path, "train_agents_r2bc_action_distance")
    assert losses[-1] < 0.6 * losses[0]
    assert sum(distance[-3:]) < sum(distance[:3])


@pytest.mark.parametrize("trained,used", [("isac", "ippo"), ("ippo", "isac")])
def test_an_expert_of_another_algorithm_is_refused(tmp_path, trained, used):
    expert = _build(tmp_path, "r2bc", trained, "vmas/navigation").algorithm.expert_checkpoint
    with pytest.raises(CheckpointError, match=f"expert checkpoint .* another algorithm \\('{trained}' there, '{used}' here\\)"):
        _build(tmp_path, "r2bc", used, "vmas/navigation", f"expert.checkpoint={expert}")


def test_an_expert_of_another_task_is_refused(tmp_path):
    expert = _build(tmp_path, "r2bc", "ippo", "vmas/navigation").algorithm.expert_checkpoint
    with pytest.raises(CheckpointError, match=r"expert checkpoint .* another task \('vmas/navigation' there, 'vmas/discovery_lidar' here\)"):
        _build(tmp_path, "r2bc", "ippo", "vmas/discovery_lidar", f"expert.checkpoint={expert}")


def test_a_missing_expert_checkpoint_is_refused(tmp_path):
    with pytest.raises(CheckpointError, match="Checkpoint not found.*point expert.checkpoint at .* of one expert run \\(Classic MARL trained on the multi-agent task\\), or leave it unset"):
        _build(tmp_path, "r2bc", "ippo", "vmas/navigation", f"expert.checkpoint={tmp_path}/none.pt")


def test_an_unknown_expert_experiment_field_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"expert.experiment has unknown experiment fields \['max_frames'\]"):
        _build(tmp_path, "r2bc", "ippo", "vmas/navigation", "+expert.experiment.max_frames=10")


def test_r2bc_accumulates_its_labels_across_iterations(tmp_path):
    experiment = _build(tmp_path, "r2bc", "ippo", "vmas/navigation", "experiment.max_n_frames=1800")
    n_agents = len(experiment.group_map["agents"])
    experiment.run()
    dataset = experiment.replay_buffers["agents"]
    stored = dataset.storage.get(list(range(len(dataset))))
    # one label per collected frame (600 a batch), n_agents to an item, every batch kept
    assert len(dataset) == 3 * (600 // n_agents)
    assert stored["agents", "r2bc_iteration"].unique().tolist() == [0, 1, 2]
    assert stored["agents", EXPERT_KEY].all()
    ages = _logged(tmp_path, "train_agents_label_age")
    assert ages[0] == 0 and ages[-1] > 0  # later updates train on earlier iterations' labels
    assert _logged(tmp_path, "train_agents_r2bc_dataset_labels") == [600 // n_agents * n_agents * i for i in (1, 2, 3)]


def test_r2bc_dataset_keeps_the_newest_labels(tmp_path):
    experiment = _build(tmp_path, "r2bc", "ippo", "vmas/navigation", "experiment.max_n_frames=1800", "r2bc.dataset_labels=600")
    experiment.run()
    dataset = experiment.replay_buffers["agents"]
    stored = dataset.storage.get(list(range(len(dataset))))
    assert len(dataset) * len(experiment.group_map["agents"]) <= 600
    assert stored["agents", "r2bc_iteration"].unique().tolist() == [2]


@pytest.mark.parametrize("task,own,full", [("vmas/navigation", 6, 18), ("pogema/lifelong", 121, 242)])
def test_pegmarl_own_discriminator_input_drops_the_neighbours(tmp_path, task, own, full):
    experiment = _build(tmp_path, "pegmarl", "ippo", task, "pegmarl.discriminator_input=own")
    algorithm = experiment.algorithm
    width = algorithm.behaviour.net[0].in_features - own
    assert algorithm.transition.net[0].in_features == 2 * own + width
    assert _build(tmp_path, "pegmarl", "ippo", task).algorithm.behaviour.net[0].in_features == full + width
    spec = experiment.observation_spec["agents", "observation"]
    observation = spec.rand()
    action = experiment.action_spec["agents", "action"].rand()
    moved = observation.clone()
    moved.flatten(-len(spec.shape) + 1)[..., ~algorithm.observed] += 1.0  # N_i moved
    assert all(torch.equal(a, b) for a, b in zip(algorithm._inputs(observation, action, observation), algorithm._inputs(moved, action, moved)))


def test_an_unknown_discriminator_input_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"pegmarl.discriminator_input must be one of \('full', 'own'\), got 'both'"):
        _build(tmp_path, "pegmarl", "ippo", "vmas/navigation", "pegmarl.discriminator_input=both")
