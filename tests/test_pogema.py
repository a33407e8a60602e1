"""POGEMA lifelong: Follower's observation, throughput, the shared ResNet and MATES on it."""
import numpy as np
import pytest
import torch
from pogema import GridConfig
from torchrl.envs.utils import check_env_specs

from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.models.mates_cnn import MatesCnn
from benchmarl_mates.tasks.pogema.env import PogemaLifelongEnv, _PogemaLifeLongNoObservation
from benchmarl_mates.tasks.pogema.task import throughput
from conftest import solo_tensors

MAP = """
.......
...#...
...#...
.......
"""
SMALL = ["task.num_agents=4", "task.size=12", "task.episode_length=20"]


def _env_on(agents_xy, targets_xy, episode_length=20):
    """An env whose only instance plays MAP with the given starts and first goals (each
    followed by the far corner as the next goal)."""
    targets_xy = [[list(goal), [3, 6]] for goal in targets_xy]
    env = PogemaLifelongEnv(num_envs=1, num_agents=len(agents_xy), size=8, num_maps=1, episode_length=episode_length)
    config = GridConfig(map=MAP, agents_xy=agents_xy, targets_xy=targets_xy, on_target="restart", obs_radius=5, seed=0, collision_system="soft", max_episode_steps=episode_length)
    pogema = _PogemaLifeLongNoObservation(config)
    env.start(0, pogema)
    env._maps = [pogema.grid.get_obstacles(ignore_borders=True)]
    env._paths = [None]
    return env, pogema


def test_specs():
    check_env_specs(PogemaLifelongEnv(num_envs=2, num_agents=3, size=10, seed=1))


def test_observation_channels_on_a_hand_made_map():
    env, _ = _env_on(agents_xy=[(1, 1), (3, 1)], targets_xy=[(1, 5), (0, 0)])
    obs = env._observe(0)[0]  # agent 0, (2, 11, 11); the agent is at the centre (5, 5)
    assert obs.shape == (2, 11, 11)
    # obstacles: the wall at (1,3),(2,3) and the border around the 4 x 7 map
    assert obs[0, 5, 7] == -1 and obs[0, 6, 7] == -1
    assert (obs[0, 3, 3:11] == -1).all()  # the border row above the map
    assert obs[0, 6, 5] == 0  # free cell below the agent, off the path (ties go up first)
    # path: 6 cells from the agent to its goal (1, 5) -> window (5, 9), each a step apart
    path = np.argwhere(obs[0] == 1)
    assert len(path) == 6 and [5, 9] in path.tolist()
    cells = [(5, 5)]
    remaining = {tuple(c) for c in path.tolist()}
    while remaining:
        (nxt,) = [c for c in remaining if abs(c[0] - cells[-1][0]) + abs(c[1] - cells[-1][1]) == 1]
        cells.append(nxt)
        remaining.remove(nxt)
    assert cells[-1] == (5, 9)
    # agents: itself at the centre and its neighbour two rows down
    assert np.argwhere(obs[1] == 1).tolist() == [[5, 5], [7, 5]]


def test_solo_counterpart_sees_only_itself():
    env, _ = _env_on(agents_xy=[(1, 1)], targets_xy=[(1, 5)])
    assert np.argwhere(env._observe(0)[0, 1] == 1).tolist() == [[5, 5]]


def test_throughput_of_a_scripted_episode():
    # One agent two cells left of its goal: right, right reaches it; then it idles.
    env, pogema = _env_on(agents_xy=[(0, 0)], targets_xy=[(0, 2)], episode_length=4)
    script = iter([4, 4, 0, 0])

    def scripted(td):
        td["agents", "action"] = torch.tensor([[next(script)]])
        return td

    rollout = env.rollout(4, scripted, auto_reset=False, tensordict=env._output(env._observe(0)[None], np.zeros((1, 1), bool)))
    assert rollout["next", "agents", "info", "goal_reached"].sum() == 1
    assert throughput(rollout).item() == pytest.approx(1 / 4)
    # Follower's reward: 0.1 for each of the two steps along the path
    assert rollout["next", "agents", "reward"].sum().item() == pytest.approx(0.2)


def test_path_channel_follows_new_goals_without_relooking_every_agent():
    # Only agents whose goal changed get a new path-table row per step; the observation
    # must equal one built from scratch (every row looked up), warm cache or not.
    rng = np.random.default_rng(0)
    lazy = PogemaLifelongEnv(num_envs=1, num_agents=12, size=8, num_maps=1, episode_length=200, seed=3)
    warm = PogemaLifelongEnv(num_envs=1, num_agents=12, size=8, num_maps=1, episode_length=200, seed=3)
    warm.warm_path_cache()
    lazy_td, warm_td, new_goals = lazy.reset(), warm.reset(), 0
    for _ in range(150):
        action = torch.as_tensor(rng.integers(0, 5, (1, 12)))
        lazy_td["agents", "action"], warm_td["agents", "action"] = action, action.clone()
        lazy_td, warm_td = lazy.step(lazy_td)["next"], warm.step(warm_td)["next"]
        new_goals += int(lazy_td["agents", "info", "goal_reached"].sum())
        scratch = torch.as_tensor(lazy._observe(0))  # all rows looked up again
        assert torch.equal(lazy_td["agents", "observation"][0], scratch)
        assert torch.equal(warm_td["agents", "observation"], lazy_td["agents", "observation"])
    assert new_goals >= 5  # the test saw goals change


@pytest.mark.parametrize("model,count", [("layers/pogema_resnet", 121_542), ("mates", 8_931), ("mates_nh", 1_186)])
def test_parameter_counts(build, model, count):
    experiment = build(model, "pogema/lifelong", *SMALL)
    assert experiment_parameter_counts(experiment)["agents"].trainable == count
    assert list(experiment.optimizers["agents"]) == ["loss_objective"]  # one optimizer, summed loss


def test_identity_adapter_starts_as_the_solo_policy_through_the_general_path(build):
    """MatesCnn's backbone is no BenchMARL Mlp: the adapted image goes back into the batch
    (split, tensordict) and the solo ResNet reads it there."""
    experiment = build("mates", "pogema/lifelong", *SMALL)
    batch = experiment.test_env.rollout(3, experiment.policy)
    for network in (experiment.losses["agents"].actor_network, experiment.losses["agents"].critic_network):
        (mates,) = [m for m in network.modules() if isinstance(m, MatesCnn)]
        assert not mates.flat_backbone
        with torch.no_grad():
            assert torch.equal(mates(batch.clone())[mates.out_key], mates.backbone(batch.clone())[mates.out_key])


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pogema")
    experiment = experiment_from_overrides(
        ["algorithm=ippo", "model=mates", "task=pogema/lifelong", "experiment=ci", f"experiment.save_folder={folder}", *SMALL]
    )
    loss = experiment.losses["agents"]
    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    return experiment, before


def test_with_the_critic_loss_off_the_shared_adapter_trains_on_the_actor_loss(tmp_path):
    # algorithm.critic_coef=0: torchrl computes no critic loss, and the summed loss is the actor's
    experiment = experiment_from_overrides(
        ["algorithm=ippo", "model=mates_nh", "task=pogema/lifelong", "experiment=ci", f"experiment.save_folder={tmp_path}",
         "algorithm.critic_coef=0", "+solo.algorithm.critic_coef=1.0", *SMALL]
    )
    loss = experiment.losses["agents"]
    trainable = {n: p.detach().clone() for n, p in loss.named_parameters() if p.requires_grad}
    experiment.run()
    moved = [n for n, p in loss.named_parameters() if n in trainable and not torch.equal(p, trainable[n])]
    assert moved and sorted(moved) == sorted(trainable) and all(".adapter." in n for n in moved), moved


def test_encoder_and_adapter_are_one_module_for_actor_and_critic(trained):
    experiment, _ = trained
    loss = experiment.losses["agents"]
    actor = dict(loss.actor_network.named_parameters())
    critic = dict(loss.critic_network.named_parameters())
    shared = {id(p) for p in actor.values()} & {id(p) for p in critic.values()}
    assert len(shared) == 4 + 6  # adapter (2 convs) + encoder (3 convs)


def test_frozen_parts_bit_identical_to_the_solo_checkpoint(trained):
    experiment, before = trained
    checkpoint = experiment.model_config.checkpoint
    loss = experiment.losses["agents"]
    for network, params in (("actor", loss.actor_network_params), ("critic", loss.critic_network_params)):
        solo = solo_tensors(checkpoint, network)
        frozen = {n: p for n, p in params.flatten_keys(".").items() if not p.requires_grad}
        assert len(frozen) == (8 if network == "actor" else 6)  # encoder + policy head / encoder
        for name, param in frozen.items():
            suffix = name.split("backbone.model.", 1)[1]
            (value,) = [v for k, v in solo.items() if k.endswith(suffix)]
            assert torch.equal(param, value), name
    for name, param in loss.named_parameters():
        if param.requires_grad:  # adapter and value head
            assert not torch.equal(param, before[name]), name
