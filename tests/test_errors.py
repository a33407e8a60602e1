"""Bad input stops before any training, with an error that names the fix."""
import json
import re
import shutil
import sys

import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.checkpoints import CheckpointError
from benchmarl_mates.tasks.plugins import MatesTask, TaskPluginError
from benchmarl_mates.tasks.vmas import NAVIGATION_PROFILE
from conftest import ci_overrides, solo_run


def test_solo_checkpoint_of_another_observation_size(tmp_path):
    # A solo policy trained with 8 lidar rays (14 features) cannot drive 18-feature agents.
    checkpoint = solo_run(tmp_path, cache=tmp_path / "other", n_lidar_rays=8).checkpoint()
    with pytest.raises(CheckpointError, match=r"another task_config \(n_lidar_rays: 8 there, None here\)"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))


def test_a_checkpoint_set_on_the_model_is_checked_as_the_solo_checkpoint_is(tmp_path):
    # model.checkpoint= is a second door to the solo weights: it gets the same checks
    checkpoint = solo_run(tmp_path, cache=tmp_path / "other", n_lidar_rays=8).checkpoint()
    with pytest.raises(CheckpointError, match=r"another task_config \(n_lidar_rays: 8 there, None here\)"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"model.checkpoint={checkpoint}"))


def test_an_isac_run_refuses_solo_q_networks_of_another_count(tmp_path):
    import shutil

    isac = solo_run(tmp_path, algorithm="isac").checkpoint()
    bare = tmp_path / "mine" / "checkpoint.pt"  # no run.json: checked by what it holds
    bare.parent.mkdir()
    shutil.copy(isac, bare)
    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={bare}", "algorithm.num_qvalue_nets=3")
    overrides[0] = "algorithm=isac"
    with pytest.raises(CheckpointError, match=r"solo critic in .* is not SAC's 3 stacked Q-networks .* another algorithm than ISAC"):
        experiment_from_overrides(overrides)


def test_missing_solo_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match="not found.*solo.checkpoint"):
        experiment_from_overrides(
            ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={tmp_path}/none.pt")
        )


def test_not_a_benchmarl_checkpoint(tmp_path):
    torch.save({"weights": torch.zeros(3)}, tmp_path / "foreign.pt")
    with pytest.raises(CheckpointError, match="not a BenchMARL experiment checkpoint"):
        experiment_from_overrides(
            ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={tmp_path}/foreign.pt")
        )


def test_task_without_single_agent_counterpart(tmp_path):
    with pytest.raises(Exception, match="vmas/balance' has no single-agent counterpart"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/balance"))


def test_discovery_without_agent_lidar_points_to_the_lidar_task(tmp_path):
    with pytest.raises(Exception, match="task=vmas/discovery_lidar"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/discovery"))


def test_centralised_critic_is_refused(tmp_path):
    checkpoint = solo_run(tmp_path).checkpoint()
    with pytest.raises(ValueError, match="decentralised inputs"):
        experiment_from_overrides(
            [
                "algorithm=mappo", "model=mates", "task=vmas/navigation", "experiment=ci",
                f"experiment.save_folder={tmp_path}", f"model.checkpoint={checkpoint}",
                "model@critic_model=layers/mates", f"critic_model.checkpoint={checkpoint}",
                "model.backbone={name: mlp, num_cells: [256, 256], layer_class: torch.nn.Linear, activation_class: torch.nn.Tanh, activation_kwargs: null, norm_class: null, norm_kwargs: null, num_feature_dims: 1}",
                "critic_model.backbone=${model.backbone}",
            ]
        )


# A table of bad inputs, as a new user makes them: each stops before training with the
# package's message, and trains, caches and overwrites nothing.

def _checkpoints_under(folder):
    return sorted(str(p) for p in folder.rglob("checkpoint_*.pt"))


@pytest.fixture
def untouched(tmp_path, monkeypatch):
    """The test runs on a cache of its own (the session's is shared by the xdist workers),
    and asserts after it that no checkpoint appeared there or in the run folder."""
    cache = tmp_path / "own_cache"
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(cache))
    yield
    assert _checkpoints_under(cache) == [] and _checkpoints_under(tmp_path) == [], "something trained"


BAD_OVERRIDES = {
    "no solo frames": (["+solo.experiment.max_n_frames=0"], r"solo.experiment.max_n_frames=0: must be a whole number >= 1 \(or null: unset\); e.g. solo.experiment.max_n_frames=600000\."),
    "negative frames": (["experiment.max_n_frames=-5"], r"experiment.max_n_frames=-5: must be a whole number >= 1 \(or null: unset\)"),
    # numbers checked for their meaning, nan and inf refused, the example the algorithm's default
    "a non-finite lambda": (["algorithm.lmbda=nan"], r"algorithm.lmbda=nan: must be a number in \[0, 1\]; e.g. algorithm.lmbda=0.9\."),
    "an infinite clip in the solo phase": (["+solo.algorithm.clip_epsilon=inf"], r"solo.algorithm.clip_epsilon=inf: must be a number > 0; e.g. solo.algorithm.clip_epsilon=0.2\."),
    "a non-finite critic coefficient": (["algorithm.critic_coef=-inf"], r"algorithm.critic_coef=-inf: must be a number >= 0"),
    "a discount past 1": (["experiment.gamma=1.5"], r"experiment.gamma=1.5: must be a number in \[0, 1\]; e.g. experiment.gamma=0.99\."),
    "a target update past 1": (["experiment.polyak_tau=2"], r"experiment.polyak_tau=2.0: must be a number in \(0, 1\]"),
    "no evaluation interval": (["experiment.evaluation_interval=0"], r"experiment.evaluation_interval=0: must be a whole number >= 1"),
    "a restore file that is not there": (["experiment.restore_file=/nowhere/checkpoint_600.pt"], r"experiment.restore_file=/nowhere/checkpoint_600.pt: no such file\. Point it at a checkpoints/checkpoint_<frames>.pt"),
    "a save folder that is not there": (["experiment.save_folder=/nowhere/runs"], r"experiment.save_folder=/nowhere/runs does not exist: BenchMARL makes each run's folder inside it.*mkdir -p /nowhere/runs"),
    "a negative SAC temperature": (["algorithm=isac", "algorithm.alpha_init=-1"], r"algorithm.alpha_init=-1.0: must be a number > 0; e.g. algorithm.alpha_init=1.0\."),
    "a mixer of no width": (["algorithm=qmix", "experiment.prefer_continuous_actions=false", "algorithm.mixing_embed_dim=0"], r"algorithm.mixing_embed_dim=0: must be a whole number >= 1; e.g. algorithm.mixing_embed_dim=32\."),
    "an adapter of zero units": (["model.adapter_num_cells=[0]"], r"model.adapter_num_cells=\[0\]: must be a list of whole numbers >= 1; e.g. model.adapter_num_cells=\[64\]\."),
    "an adapter of negative width": (["model.adapter_num_cells=[-5]"], r"model.adapter_num_cells=\[-5\]: must be a list of whole numbers >= 1"),
    "an adapter-only network of zero units": (["model=adapter_only", "model.adapter_num_cells=[0]"], r"model.adapter_num_cells=\[0\]: must be a list of whole numbers >= 1"),
    "a POGEMA adapter of no channels": (["task=pogema/lifelong", "model.adapter_channels=0"], r"model.adapter_channels=0: must be a whole number >= 1; e.g. model.adapter_channels=32\."),
    "a centralised critic of zero units": (["algorithm=mappo", "critic_model.num_cells=[0]"], r"critic_model.num_cells=\[0\]: must be a list of whole numbers >= 1"),
    "unknown adapter init": (["model.adapter_init=foo"], r"model.adapter_init must be one of \('plain', 'identity', 'solo_view'\), got 'foo'"),
    "unknown adapter input norm": (["model.adapter_input_norm=batch"], r"model.adapter_input_norm must be one of \('none', 'layer'\), got 'batch'"),
    "unknown solo experiment field": (["+solo.experiment.max_frames=10"], r"solo.experiment has unknown experiment fields \['max_frames'\]"),
    "unknown solo algorithm field": (["+solo.algorithm.entropy=0.1"], r"solo.algorithm has unknown algorithm fields \['entropy'\]: .*\+solo.algorithm.entropy_coef=0.0"),
    "MATES-NH with a centralised critic": (["algorithm=mappo", "model=mates_nh"], r"model=mates_nh does not run under algorithm=mappo: .*use model=mates\. It runs under algorithm=ippo\|isac\|iddpg\."),
    "MATES-NH under a Q-value policy": (["algorithm=qmix", "model=mates_nh", "experiment.prefer_continuous_actions=false"], r"model=mates_nh does not run under algorithm=qmix: .*the policy is the Q-network.*use model=mates"),
    # algorithms and tasks that cannot go together, refused before the solo phase
    "MAPPO on POGEMA": (["algorithm=mappo", "task=pogema/lifelong"], r"algorithm=mappo on task=pogema/lifelong: mappo's centralised critic is BenchMARL's MLP.*POGEMA's are images.*On pogema/lifelong MATES runs under algorithm=ippo\|iql\|vdn\|qmix\."),
    "MASAC on POGEMA": (["algorithm=masac", "task=pogema/lifelong"], r"algorithm=masac on task=pogema/lifelong: masac's centralised critic"),
    "ISAC on POGEMA": (["algorithm=isac", "task=pogema/lifelong"], r"algorithm=isac on task=pogema/lifelong: the POGEMA solo network is the Follower ResNet"),
    "IDDPG on POGEMA": (["algorithm=iddpg", "task=pogema/lifelong"], r"algorithm=iddpg on task=pogema/lifelong: iddpg does not act in discrete actions, which are the ones pogema/lifelong has\. On pogema/lifelong MATES runs under"),
    "MADDPG on POGEMA, Solo": (["algorithm=maddpg", "model=solo", "task=pogema/lifelong"], r"algorithm=maddpg on task=pogema/lifelong: maddpg does not act in discrete actions"),
    "an expert-guided baseline under MASAC": (["algorithm=masac", "model=r2bc"], r"model=r2bc does not run under algorithm=masac: R2BC is the paper's baseline under IPPO and ISAC only"),
    "observe all goals": (["task.observe_all_goals=true"], r"observe_all_goals=True .* no single-agent counterpart"),
    "no agents": (["task.n_agents=0"], r"task.n_agents=0: vmas/navigation needs at least one agent; set task.n_agents to 1"),
    "more agents per goal than agents": (
        ["task.n_agents=2", "task.agents_with_same_goal=3"],
        r"task.agents_with_same_goal=3 must lie between 1 and task.n_agents=2",
    ),
    # options this package owns: typed and range-checked before anything trains
    "negative learning rate": (["model.lr=-1"], r"model.lr=-1: must be a number > 0 \(or null: unset\); e.g. model.lr=5e-4"),
    "learning rate not a number": (["model.lr=abc"], r"model.lr='abc': must be a number > 0"),
    "boolean given a word": (["model.check_finite=maybe"], r"model.check_finite='maybe': must be true or false"),
    "critic boolean given a word": (["critic_model.train_head=no"], r"model.train_head='no': must be true or false"),
    "solo boolean given a word": (["solo.retrain=yes"], r"solo.retrain='yes': must be true or false"),
    "negative shaping weight": (["model=pegmarl", "pegmarl.eta=-1"], r"pegmarl.eta=-1: must be a number >= 0"),
    "zero discriminator updates": (["model=pegmarl", "pegmarl.updates=0"], r"pegmarl.updates=0: must be a whole number >= 1"),
    "unknown pegmarl option": (["model=pegmarl", "+pegmarl.etaa=1"], r"pegmarl has no option etaa: its options are eta, .*remove the override or fix its spelling"),
    "unknown solo option": (["+solo.retrian=true"], r"solo has no option retrian: its options are checkpoint, "),
    "empty R2BC dataset": (["model=r2bc", "r2bc.dataset_labels=0"], r"r2bc.dataset_labels=0: must be a whole number >= 1"),
    "zero minibatch size": (["experiment.on_policy_minibatch_size=0"], r"experiment.on_policy_minibatch_size=0: must be a whole number >= 1"),
    "negative experiment learning rate": (["experiment.lr=-1"], r"experiment.lr=-1.0: must be a number > 0"),
    "negative critic warm-up": (["algorithm=isac", "algorithm.critic_warmup_frames=-5"], r"algorithm.critic_warmup_frames=-5: must be a whole number >= 0"),
    "a negative seed": (["seed=-1"], r"seed=-1: must be a whole number in \[0, 2\*\*32\); e.g. seed=0\."),
    "a seed numpy cannot take": (["seed=1099511627776"], r"seed=1099511627776: must be a whole number in \[0, 2\*\*32\)"),
    # options where they mean nothing, or at values that switch learning off (algorithms/option_scope.py)
    "a warm-up under an algorithm without one": (["+algorithm.critic_warmup_frames=600"], r"algorithm.critic_warmup_frames=600: ippo has no such option: it means something only under ISAC, MAPPO, MASAC and MADDPG.*Drop it\."),
    # the warm-up holds whole batches (600 frames at experiment=ci): 599 held none, 601 to 1199 one
    "a warm-up that is not whole batches": (["algorithm=mappo", "algorithm.critic_warmup_frames=599"], r"algorithm.critic_warmup_frames=599 is not a whole number of batches of 600 frames: .* it would hold 0 frames, not 599\. Set a multiple of 600 \(e\.g\. 600\)"),
    "a warm-up a batch and a bit": (["algorithm=isac", "algorithm.critic_warmup_frames=1199"], r"algorithm.critic_warmup_frames=1,?199 is not a whole number of batches of 600 frames: .* it would hold 600 frames, not 1,199"),
    "a warm-up as long as the run": (["algorithm=mappo", "algorithm.critic_warmup_frames=1000000"], r"algorithm.critic_warmup_frames=1000000 holds the actor \(and SAC's temperature\) for the whole run of 1,200 frames: the policy would never train"),
    "the actor's last layer trained under IPPO": (["model.train_head=true"], r"model.train_head=true: it means something only under IQL, VDN and QMIX, whose policy is the Q-network \(an actor's last layer is the single-agent policy's own, which stays frozen; MATES' value head is the critic's: critic_model.train_head\), not under ippo"),
    "a POGEMA map too small": (["task=pogema/lifelong", "task.size=2"], r"pogema cannot place 64 agents .*task.size=2, task.density=0.3.*use a larger task.size"),
    # task fields: checked like the package's options, the example their default
    "a negative lidar range": (["task.lidar_range=-0.35"], r"task.lidar_range=-0.35: must be a number > 0; e.g. task.lidar_range=0.35\."),
    "no steps per episode": (["task.max_steps=0"], r"task.max_steps=0: must be a whole number >= 1; e.g. task.max_steps=100\."),
    "agents without a radius": (["task.agent_radius=0"], r"task.agent_radius=0.0: must be a number > 0; e.g. task.agent_radius=0.1\."),
    "no target lidar rays": (["task=vmas/discovery_lidar", "task.n_lidar_rays_entities=0"], r"task.n_lidar_rays_entities=0: must be a whole number >= 1; e.g. task.n_lidar_rays_entities=15\."),
    "no covering range": (["task=vmas/discovery_lidar", "task.covering_range=-1"], r"task.covering_range=-1.0: must be a number > 0; e.g. task.covering_range=0.25\."),
    "more agents per target than agents": (["task=vmas/discovery_lidar", "task.agents_per_target=9"], r"task.agents_per_target=9 is more than task.n_agents=8: no target could ever be covered"),
    "an obstacle density past 1": (["task=pogema/lifelong", "task.density=1.5"], r"task.density=1.5: must be a number in \[0, 1\); e.g. task.density=0.3\."),
    "an unknown collision system": (["task=pogema/lifelong", "task.collision_system=bumper"], r"task.collision_system='bumper': must be one of soft, priority, block_both; e.g. task.collision_system=soft\."),
    "an unknown reward": (["task=pogema/lifelong", "task.reward=coins"], r"task.reward='coins': must be one of path, goal"),
    "an activation class that does not exist": (["model.adapter_activation_class=torch.nn.Tanhh"], r"model.adapter_activation_class=torch.nn.Tanhh: no such class \(a dotted name of an importable class is needed\); e.g. model.adapter_activation_class=torch.nn.Tanh\."),
    "a POGEMA map pogema does not hold": (["task=pogema/lifelong", "task.map_name=nowhere"], r"task.map_name=nowhere: pogema's grid registry holds no map of that name, so pogema would draw a random map instead"),
    "a map seed numpy refuses": (["task=pogema/lifelong", "task.seed=-1"], r"task.seed=-1: must be a whole number in \[0, 2\*\*32\); e.g. task.seed=0\."),
    "no observation radius": (["task=pogema/lifelong", "task.obs_radius=0"], r"task.obs_radius=0: must be a whole number >= 1; e.g. task.obs_radius=5\."),
}


@pytest.mark.parametrize("case", list(BAD_OVERRIDES))
def test_bad_override_stops_before_training(tmp_path, untouched, case):
    overrides, message = BAD_OVERRIDES[case]
    command = ci_overrides(tmp_path)
    command = [c for c in command if not any(c.split("=")[0] == o.split("=")[0] for o in overrides)]
    with pytest.raises(Exception, match=message):
        experiment_from_overrides(command + overrides)


def test_a_frame_budget_of_part_of_a_batch_is_rounded_up_and_said(tmp_path, capsys):
    # experiment=ci collects 600 frames a batch: a budget of 100 trains 600, and the cache
    # key says what is trained, not what was asked
    import dataclasses

    from benchmarl_mates.option_checks import trained_frames

    run = solo_run(tmp_path)
    asked = dataclasses.replace(run.experiment_config, max_n_frames=100)
    assert trained_frames(asked, on_policy=True, prefix="solo.experiment", run="The solo run") == 600
    assert ("solo.experiment.max_n_frames=100 is not a whole number of collected batches "
            "(solo.experiment.on_policy_collected_frames_per_batch=600): the solo run trains 600 frames (1 iteration)"
            ) in capsys.readouterr().out
    rounded = dataclasses.replace(run, experiment_config=asked)
    assert "_frames600_" in rounded.key() and rounded.key() != run.key()  # the asked budget stays in the digest
    assert trained_frames(dataclasses.replace(asked, max_n_frames=1200), on_policy=True) == 1200  # whole: no line
    assert capsys.readouterr().out == ""


def test_a_checkpoint_that_would_run_code_is_refused_not_executed(tmp_path, untouched):
    import pickle

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    crafted = tmp_path / "crafted.pt"
    crafted.write_bytes(pickle.dumps({"loss_agents": Payload()}))
    with pytest.raises(CheckpointError, match=r"crafted.pt cannot be read as plain tensors \(torch.load with weights_only=True: "
                                              r".*\)\. It is not read any other way, because that could run code from the file"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={crafted}"))
    assert not marker.exists()


def test_a_team_checkpoint_is_not_a_solo_checkpoint(tmp_path):
    # A 3-agent Classic MARL run (same 18 features, so every shape fits).
    classic = experiment_from_overrides(ci_overrides(tmp_path, "layers/mlp"))
    classic.run()
    (checkpoint,) = tmp_path.rglob("checkpoint_*.pt")
    with pytest.raises(CheckpointError, match="holds the experience of 3 agents.*trained alone"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))
    # nor one to restore a MATES run from: refused before the solo phase trains
    cache = tmp_path / "fresh_cache"
    with pytest.raises(ValueError, match=r"experiment.restore_file=.* is a checkpoint of a 'ippo_navigation_mlp' run "
                                         r"\(algorithm_task_model\), this run is 'matesippo_navigation_mates'.*model=layers/mlp"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"experiment.restore_file={checkpoint}",
                                               f"solo.cache_dir={cache}"))
    assert not cache.exists()


def test_a_discovery_solo_with_other_lidar_counts_of_the_same_width(tmp_path):
    # 16 target rays + 11 agent rays: 31 features, as the paper's 15 + 12.
    run = solo_run(tmp_path, "vmas/discovery_lidar", cache=tmp_path / "c", n_lidar_rays_entities=16, n_lidar_rays_agents=11)
    checkpoint = run.checkpoint()
    with pytest.raises(CheckpointError, match="n_lidar_rays_agents: 11 there, 12 here.*n_lidar_rays_entities: 16 there, 15 here"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/discovery_lidar", f"solo.checkpoint={checkpoint}"))


@pytest.mark.parametrize("trained,used", [("isac", "ippo"), ("ippo", "isac")])
def test_a_solo_of_another_algorithm(tmp_path, trained, used):
    checkpoint = solo_run(tmp_path, algorithm=trained).checkpoint()  # cached for the session
    command = ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}")
    command[0] = f"algorithm={used}"
    with pytest.raises(CheckpointError, match=f"another algorithm \\('{trained}' there, '{used}' here\\)"):
        experiment_from_overrides(command)


@pytest.mark.parametrize("trained,used", [("isac", "ippo"), ("ippo", "isac")])
def test_a_record_less_solo_of_another_algorithm_names_the_critic(tmp_path, trained, used):
    checkpoint = _without_record(tmp_path, solo_run(tmp_path, algorithm=trained).checkpoint())
    command = ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}")
    command[0] = f"algorithm={used}"
    # read from what the checkpoint holds: its loss's family, named with its algorithms
    theirs, ours = ("SAC", "PPO") if trained == "isac" else ("PPO", "SAC")
    with pytest.raises(CheckpointError, match=rf"The solo checkpoint .* was written by a {theirs} \(.*\) loss, and this "
                                              rf"run's algorithm reads a {ours} \(.*\) one.*Point solo.checkpoint at"):
        experiment_from_overrides(command)


@pytest.mark.parametrize("trained,used", [("ippo", "iql"), ("iql", "ippo")])
def test_a_discrete_ppo_actor_and_a_q_network_of_the_same_shapes_are_told_apart(tmp_path, trained, used):
    # IPPO's discrete actor (18 -> 256 -> 256 -> 9) has the shapes of IQL's Q-network: logits
    # would load as Q-values; the loss's own networks tell them apart
    discrete = "experiment.prefer_continuous_actions=false"
    solo = experiment_from_overrides([*ci_overrides(tmp_path, "mates", "vmas/navigation", discrete)[1:],
                                      f"algorithm={trained}"]).model_config.checkpoint
    checkpoint = _without_record(tmp_path, __import__("pathlib").Path(solo))
    command = [*ci_overrides(tmp_path, "mates", "vmas/navigation", discrete, f"solo.checkpoint={checkpoint}")[1:],
               f"algorithm={used}"]
    theirs, ours = ("PPO", "Q-learning") if trained == "ippo" else ("Q-learning", "PPO")
    with pytest.raises(CheckpointError, match=rf"written by a {theirs} \(.*\) loss, and this run's algorithm reads a "
                                              rf"{ours} \(.*\) one: its policy's outputs would be read as something else"):
        experiment_from_overrides(command)


@pytest.mark.parametrize("trained,used", [("ippo", "iql"), ("iql", "ippo")])
def test_a_model_level_solo_network_of_another_family_is_refused_by_what_the_checkpoint_holds(tmp_path, trained, used):
    # BenchMARL's own algorithm with this package's model (model=layers/mates): no algorithm
    # of this package checks the checkpoint, so the model reads which network the checkpoint's
    # loss holds in its policy's place (an IPPO actor's logits have a Q-network's shapes)
    from benchmarl_mates.tasks.registry import profile_of

    discrete = "experiment.prefer_continuous_actions=false"
    solo = experiment_from_overrides([*ci_overrides(tmp_path, "mates", "vmas/navigation", discrete)[1:],
                                      f"algorithm={trained}"]).model_config.checkpoint
    backbone = profile_of("vmas/navigation").solo_network()
    spelled = ",".join(f"{k}:{v if v is not None else 'null'}" for k, v in backbone.items()).replace(" ", "")
    command = [f"algorithm={used}", "model=layers/mates", "task=vmas/navigation", "experiment=ci", discrete,
               f"experiment.save_folder={tmp_path}", f"model.backbone={{{spelled}}}", f"model.checkpoint={solo}"]
    theirs, ours = ("PPO", "a Q-network") if trained == "ippo" else ("Q-learning", "an actor")
    with pytest.raises(CheckpointError, match=rf"The solo policy in .*: the checkpoint was written by a {theirs} \(.*\) "
                                              rf"loss, but this run's policy is {ours}"):
        experiment_from_overrides(command)


def _without_record(tmp_path, checkpoint):
    """A copy of ``checkpoint`` as a user's own BenchMARL run would leave it (no run.json)."""
    import shutil

    copy = tmp_path / "users_run" / "checkpoints" / checkpoint.name
    copy.parent.mkdir(parents=True)
    shutil.copy(checkpoint, copy)
    return copy


def test_a_users_own_solo_run_without_a_record_is_accepted(tmp_path, capsys):
    checkpoint = _without_record(tmp_path, solo_run(tmp_path).checkpoint())
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))
    assert experiment.model_config.checkpoint == str(checkpoint)
    assert (f"solo checkpoint {checkpoint} has no record of this package's (run.json): checked for its agents and "
            "algorithm family and, when loaded, its tensors' shapes; the task and task settings it was trained on "
            "cannot be checked") in capsys.readouterr().out


def _users_solo_run(tmp_path, *overrides, algorithm="ippo"):
    """The checkpoint of a user's own one-agent BenchMARL run of Navigation (no record)."""
    experiment = experiment_from_overrides([f"algorithm={algorithm}", "model=layers/mlp", "task=vmas/navigation", "experiment=ci",
                                            f"experiment.save_folder={tmp_path}", "task.n_agents=1",
                                            "experiment.checkpoint_at_end=true", *overrides])
    experiment.run()
    (checkpoint,) = tmp_path.rglob("checkpoint_*.pt")
    return checkpoint


@pytest.mark.parametrize("as_plugin", [False, True])
def test_mates_on_a_team_of_one_says_what_its_adapter_learns_from(tmp_path, monkeypatch, capsys, as_plugin):
    """Allowed (MATES on the counterpart itself, a sanity run), and said in one line, for a
    shipped task and a plugin's alike (whose team-episode N_i test it skips); the check
    refuses it (tests/test_check.py): N_i cannot be tested without a team."""
    from benchmarl_mates.prerequisites import step

    if as_plugin:  # Navigation taken as not shipped: the run checks it as the check command does
        monkeypatch.setattr(step, "SHIPPED_TASKS", frozenset())
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "task.n_agents=1"))
    assert len(experiment.group_map["agents"]) == 1
    assert ("group 'agents' has one agent: a team of one shows no other agent, so N_i (TaskProfile.neighbours) holds "
            "only what the counterpart shows there: the adapter learns from o_i alone") in capsys.readouterr().out


def test_a_solo_policy_of_another_action_type_names_the_setting(tmp_path):
    checkpoint = _users_solo_run(tmp_path, "experiment.prefer_continuous_actions=false")  # 9 logits
    with pytest.raises(CheckpointError, match=r"of the solo actor in .* is \(9, 256\): the checkpoint's network outputs 9 "
                                              r"numbers per agent, this run's 4: another action type.*experiment.prefer_continuous_actions"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))


def test_a_q_network_given_as_the_critic_names_the_setting_and_its_family(tmp_path):
    checkpoint = _users_solo_run(tmp_path, algorithm="iql")
    with pytest.raises(CheckpointError, match=r"was written by a Q-learning \(IQL, VDN, QMIX: the policy is a Q-network.*"
                                              r"reads a PPO .*Point critic_model.checkpoint at a checkpoint"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"critic_model.checkpoint={checkpoint}"))


def test_a_solo_network_of_another_width_names_the_backbone(tmp_path):
    checkpoint = _users_solo_run(tmp_path, "model.num_cells=[128, 128]")
    with pytest.raises(CheckpointError, match=r"the checkpoint's network has hidden widths \[128, 128\], this run's \[256, 256\]\. "
                                              r"Set model.backbone \(its num_cells\) to the checkpoint's architecture"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))


def test_an_empty_solo_checkpoint_override_means_train(tmp_path):
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "solo.checkpoint="))
    assert experiment.model_config.checkpoint == str(solo_run(tmp_path).checkpoint())


@pytest.fixture(scope="module")
def trained_cache(tmp_path_factory):
    """A private solo cache holding one trained entry: each test damages its own copy."""
    cache = tmp_path_factory.mktemp("trained") / "cache"
    solo_run(cache.parent, cache=cache).checkpoint()
    return cache


def _copy_of(trained_cache, tmp_path):
    """The solo phase of ``trained_cache``'s entry, reading a copy of that cache (the entry's
    record names its checkpoint relative to the entry, so the copy is a valid entry)."""
    shutil.copytree(trained_cache, tmp_path / "cache")
    run = solo_run(tmp_path, cache=tmp_path / "cache")
    assert run.cached_checkpoint() is not None  # reused as it is, not trained
    return run


@pytest.mark.parametrize("fault,message", [
    ("corrupt record", r"The solo cache entry's record .*run.json cannot be read \(UnicodeDecodeError\)"),
    ("empty record", r"The solo cache entry's record .*run.json cannot be read \(JSONDecodeError\)"),
    ("truncated checkpoint", r"checkpoint_1200.pt is not the file its record .*run.json records"),
    ("record without checkpoint", r"checkpoint_1200.pt that its record .*run.json records is gone"),
    ("checkpoint without record", r"The solo cache entry .* has no record \(run.json\), so its files cannot be known"),
    ("checkpoint outside the entry", r"run.json cannot be read \(its checkpoint '/etc/passwd' lies outside .*\)"),
    ("digest of no type", r"run.json cannot be read \(its checkpoint_sha256 is None, not a str\)"),
    ("digest that is none", r"run.json cannot be read \(its checkpoint_sha256 of .*checkpoint_1200.pt is 'zz', not a "
                            r"sha256 \(64 hex digits\)\)"),
    ("record of a list", r"run.json cannot be read \(a list, not a record\)"),
    ("checkpoint linked to another entry's", r"checkpoint_1200.pt is not the file its record .*run.json records"),
    ("record of another run", r"The solo cache entry's record .*run.json is another run's: its key differs in seed\."),
])
def test_a_faulty_cache_entry_is_refused_naming_it_and_solo_retrain_replaces_it(tmp_path, trained_cache, monkeypatch,
                                                                                 fault, message):
    """A cache entry is user data: damaged like this, or replaced under its name (below), it is
    refused the same way, by its record and digest, naming the entry and the fix; nothing
    is trained over it until the fix is asked for."""
    run = _copy_of(trained_cache, tmp_path)
    checkpoint = run.cached_checkpoint()
    record = run.folder / "run.json"
    if fault == "corrupt record":
        record.write_bytes(b"\xff{not json")
    elif fault == "empty record":
        record.write_text("")
    elif fault == "truncated checkpoint":
        checkpoint.write_bytes(checkpoint.read_bytes()[:1000])
    elif fault == "checkpoint without record":
        record.unlink()
    elif fault == "record without checkpoint":
        checkpoint.unlink()
    elif fault == "checkpoint linked to another entry's":
        # another whole entry (its own record with its own digest) of other weights: a link to
        # its checkpoint is this entry's file, which its record does not describe
        other = tmp_path / "other_entry"
        shutil.copytree(run.folder, other)
        moved = other / checkpoint.relative_to(run.folder)
        state = torch.load(moved, weights_only=True)
        for tensor in state["loss_agents"].values():
            if torch.is_tensor(tensor) and tensor.is_floating_point():
                tensor.add_(1.0)  # other weights, of the same shapes
        torch.save(state, moved)
        from benchmarl_mates.digests import file_sha256
        (other / "run.json").write_text(json.dumps({**json.loads(record.read_text()), "checkpoint_sha256": file_sha256(moved)}))
        checkpoint.unlink()
        checkpoint.symlink_to(moved)
    else:  # a record edited by hand
        edited = json.loads(record.read_text())
        if fault == "checkpoint outside the entry":
            edited["checkpoint"] = "/etc/passwd"
        elif fault == "record of another run":  # as another seed's entry copied in: its own checkpoint and digest
            edited["key"]["seed"] = 1
        elif fault == "record of a list":
            edited = [edited]
        else:
            edited["checkpoint_sha256"] = None if fault == "digest of no type" else "zz"
        record.write_text(json.dumps(edited))
    before = _checkpoints_under(tmp_path / "cache")
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    (tmp_path / "run").mkdir()
    with pytest.raises(CheckpointError, match=message + rf".*The solo cache entry {re.escape(str(run.folder))} does not "
                                              r"match this run or its own record: train it again with solo.retrain=true, "
                                              r"or delete that folder\.") as error:
        experiment_from_overrides(ci_overrides(tmp_path / "run", "mates"))
    assert "solo.checkpoint" not in str(error.value)  # nothing of the user's was set: it speaks of the cache
    assert _checkpoints_under(tmp_path / "cache") == before  # nothing trained over it
    if fault == "truncated checkpoint":  # the fix it names works
        experiment_from_overrides(ci_overrides(tmp_path / "run", "mates", "vmas/navigation", "solo.retrain=true"))
        assert run.cached_checkpoint().is_file() and _checkpoints_under(tmp_path / "cache") != before


def test_solo_retrain_forces_a_new_solo_phase(tmp_path, trained_cache, capsys):
    run = _copy_of(trained_cache, tmp_path)
    run.retrain = True
    capsys.readouterr()
    run.checkpoint()
    assert "solo phase: ippo" in capsys.readouterr().out


def test_scratch_folders_of_dead_runs_are_removed(tmp_path):
    run = solo_run(tmp_path, cache=tmp_path / "cache")
    dead = run.folder.parent / f"{run.folder.name}.tmp999999999"
    dead.mkdir(parents=True)
    run.checkpoint()
    assert not dead.exists()
    assert not list(run.folder.parent.glob("*.tmp*"))


@pytest.mark.parametrize("fault", ["permission", "read-only file system"])
def test_a_read_only_cache_names_the_setting(tmp_path, monkeypatch, untouched, fault):
    import errno
    from pathlib import Path

    from benchmarl_mates.prerequisites import cache as prerequisite_cache

    if fault == "permission":
        def refuse(self, *args, **kwargs):
            raise PermissionError(13, "Permission denied", str(self))

        monkeypatch.setattr(Path, "mkdir", refuse)  # root ignores chmod; refuse as a read-only disk does
        error, why = PermissionError, "Permission denied"
    else:  # the folder exists (mkdir writes nothing); the first file written into it fails
        (tmp_path / "read_only" / "solo").mkdir(parents=True)

        def read_only(*args, **kwargs):
            raise OSError(errno.EROFS, "Read-only file system")

        monkeypatch.setattr(prerequisite_cache.tempfile, "mkstemp", read_only)
        error, why = OSError, "Read-only file system"
    with pytest.raises(error, match=rf"read_only \(solo.cache_dir\) cannot be written \({why}\): point solo.cache_dir at a writable folder"):
        solo_run(tmp_path, cache=tmp_path / "read_only").checkpoint()


def test_a_cache_folder_linked_to_nothing_names_the_link(tmp_path, untouched):
    cache = tmp_path / "cache"
    cache.mkdir()
    (cache / "solo").symlink_to(tmp_path / "unmounted" / "solo")
    with pytest.raises(OSError, match=r"The solo cache folder .*cache/solo \(solo.cache_dir\) is a link to .*unmounted/solo, "
                                      r"which does not exist: create that folder or remove the link"):
        solo_run(tmp_path, cache=cache).checkpoint()


def test_a_disk_that_fills_while_the_solo_run_sets_up_names_the_cache(tmp_path, monkeypatch, untouched):
    import errno

    from benchmarl_mates.prerequisites import run as prerequisite_run

    def full(*args, **kwargs):  # as BenchMARL's csv logger creating its folders on a full disk
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(prerequisite_run, "Experiment", full)
    run = solo_run(tmp_path, cache=tmp_path / "cache")
    with pytest.raises(OSError, match=r"The solo cache .*cache ran out of disk space while the solo run was set up or wrote "
                                      r"its files .*point BENCHMARL_MATES_CACHE \(or solo.cache_dir\) at a folder with room"):
        run.checkpoint()
    assert not list(run.folder.parent.glob("*.tmp*"))  # the scratch is removed


def test_an_unquoted_home_in_an_override_gets_the_spelling_that_works():
    from benchmarl_mates.override_hints import home_hints

    (hint,) = home_hints(["algorithm=ippo", "solo.cache_dir=~/runs", "+reproduce.out=/abs"])
    assert hint == ("[benchmarl-mates] solo.cache_dir=~/runs: Hydra's override grammar does not take an unquoted ~ in a "
                    "value (its error follows). Write solo.cache_dir=$HOME/runs: the shell expands it.")
    assert home_hints(["~solo.cache_dir", "experiment.save_folder=/tmp/~x"]) == []  # Hydra's delete, a ~ inside


def test_benchmarl_run_prints_the_home_hint_before_hydras_error(tmp_path):
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
                           "solo.cache_dir=~/runs"], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode != 0
    hint = done.stderr.index("Write solo.cache_dir=$HOME/runs: the shell expands it.")
    assert hint < done.stderr.index("LexerNoViableAltException")


def test_check_finite_names_the_key_and_agent(build):
    experiment = build("mates", "vmas/navigation", "model.check_finite=true")
    batch = experiment.test_env.rollout(2, experiment.policy)
    batch["agents", "observation"][..., 1, 4] = float("nan")
    with pytest.raises(ValueError, match=r"Non-finite \('agents', 'observation'\).*agent\(s\) \[1\].*check_finite"):
        experiment.policy(batch)
    experiment_off = build("mates", "vmas/navigation")
    assert torch.isnan(experiment_off.policy(batch)["agents", "action"]).any()  # off: no word


def test_a_seed_that_is_not_a_number_is_named(tmp_path, untouched):
    with pytest.raises(Exception, match="seed=abc") as error:
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=abc"))
    assert "could not be converted to Integer" in str(error.value.__cause__)
    assert "full_key: seed" in str(error.value.__cause__)


def test_a_run_waits_for_another_live_process_training_the_same_key(tmp_path, capsys, monkeypatch):
    import socket
    import subprocess
    import threading
    import time

    from benchmarl_mates.prerequisites import cache

    monkeypatch.setattr(cache, "WAIT_POLL_S", 0.2)
    run = solo_run(tmp_path, cache=tmp_path / "cache")
    other = subprocess.Popen(["sleep", "2"])
    threading.Thread(target=other.wait).start()  # reaps it when it ends (a zombie counts as alive)
    busy = run.folder.parent / f"{run.folder.name}.tmp{socket.gethostname().replace('_', '-')}_{other.pid}"
    busy.mkdir(parents=True)
    start = time.monotonic()
    run.checkpoint()
    assert time.monotonic() - start >= 1.5
    assert "waiting for" in capsys.readouterr().out
    assert not busy.exists()  # its owner is gone: removed before this run trained


def test_a_silent_scratch_folder_of_another_host_is_removed(tmp_path):
    import os

    run = solo_run(tmp_path, cache=tmp_path / "cache")
    remote = run.folder.parent / f"{run.folder.name}.tmpother-host_123"
    remote.mkdir(parents=True)
    old = remote.stat().st_mtime - 3600
    os.utime(remote, (old, old))
    run.checkpoint()
    assert not remote.exists()


def test_a_solo_checkpoint_is_not_an_r2bc_expert(tmp_path):
    solo = solo_run(tmp_path, cache=tmp_path / "cache").checkpoint()
    before = _checkpoints_under(tmp_path)
    with pytest.raises(CheckpointError, match=r"expert checkpoint .* comes from a prerequisite run of kind 'solo' \(a policy trained alone"):
        experiment_from_overrides(ci_overrides(tmp_path, "r2bc", "vmas/navigation", f"expert.checkpoint={solo}"))
    assert _checkpoints_under(tmp_path) == before  # the expert did not train


def test_a_cache_without_room_stops_before_the_solo_phase_trains(tmp_path, monkeypatch):
    import collections

    from benchmarl_mates.prerequisites import cache as prerequisite_cache

    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(prerequisite_cache.shutil, "disk_usage", lambda path: usage(2**30, 2**30, 2**10))
    cache = tmp_path / "full_cache"
    with pytest.raises(OSError, match=r"The solo cache .*full_cache has 0 MiB free, but the solo run's checkpoint needs about \d+ MiB: .*BENCHMARL_MATES_CACHE"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.cache_dir={cache}"))
    assert not _checkpoints_under(cache)


@pytest.mark.parametrize("flag,value,message", [
    ("--episodes", "0", "argument --episodes: must be 1 or more, got 0"),
    ("--n-agents", "0", "argument --n-agents: must be 1 or more, got 0"),
    ("--n-agents", "two", "argument --n-agents: must be a whole number, got 'two'"),
])
def test_the_evaluator_names_its_own_flags(flag, value, message, capsys):
    from benchmarl_mates.evaluate import main

    with pytest.raises(SystemExit):
        main(["--overrides", "algorithm=ippo", "model=random", "task=vmas/navigation", flag, value])
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("task,size,message", [
    ("vmas/navigation", 500, r"team size 500: vmas/navigation could not place 500 agents within 2 s"),
    ("pogema/lifelong", 40, r"team size 40: pogema/lifelong cannot place 40 agents .*evaluate smaller team sizes \(--n-agents\)"),
])
def test_the_evaluator_refuses_a_team_it_cannot_place_before_evaluating_any(tmp_path, monkeypatch, task, size, message):
    from benchmarl_mates import evaluate

    monkeypatch.setattr(evaluate, "PLACEMENT_TIMEOUT_S", 2)
    finished = []
    extra = ["task.size=8"] if task.startswith("pogema") else []
    with pytest.raises(evaluate.PlacementError, match=message):
        evaluate.evaluate_team_sizes(["algorithm=ippo", "model=random", f"task={task}", "experiment=ci", *extra],
                                     None, [2, size], episodes=1, seed=0, finished=finished.append)
    assert finished == []  # refused before the first size ran


def test_the_evaluators_help_is_whole(capsys):
    from benchmarl_mates.evaluate import main

    with pytest.raises(SystemExit):
        main(["--help"])
    assert "written as JSON, CSV and PNG." in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("options,message", [
    (["--jobs", "0"], "--jobs must be a whole number of 1 or more, got '0'"),
    (["--team", "0"], "--team must be a whole number of 1 or more, got '0'"),
    (["--seeds", "one"], "--seeds must be comma-separated whole numbers"),
])
def test_the_reproduce_scripts_check_their_options(options, message):
    import subprocess
    from pathlib import Path

    script = Path(__file__).parents[1] / "reproduce" / "fig2.sh"
    done = subprocess.run(["bash", str(script), *options], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and message in done.stderr


def test_the_reproduce_scripts_count_the_cores_not_omp_threads():
    import os
    import subprocess
    from pathlib import Path

    common = Path(__file__).parents[1] / "reproduce" / "common.sh"
    done = subprocess.run(["bash", "-c", f"source {common} --scale ci; echo $CORES"], capture_output=True,
                          text=True, timeout=60, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert int(done.stdout.split()[-1]) == len(os.sched_getaffinity(0))


def test_a_pogema_window_wider_than_its_map_costs_one_line_before_it_starts(capsys):
    from benchmarl_mates.compose import compose_config
    from benchmarl_mates.hydra_callbacks import check_job_task

    check_job_task(compose_config(["algorithm=ippo", "model=mates", "task=pogema/lifelong", "task.size=12", "task.obs_radius=20"]))
    (line,) = [line for line in capsys.readouterr().out.splitlines() if "obs_radius" in line]
    assert line.startswith("[benchmarl-mates] task.obs_radius=20: a 41 x 41 window on a 12 x 12 map")
    assert "13.9x the cells of the paper's 11 x 11" in line and "task.obs_radius=5 is the widest window within the map" in line


@pytest.mark.parametrize("setting", ["solo.cache_dir", "BENCHMARL_MATES_CACHE"])
@pytest.mark.parametrize("fault", ["a file", "under a file"])
def test_a_cache_that_is_a_file_or_cannot_be_made_names_its_setting(tmp_path, monkeypatch, setting, fault):
    (tmp_path / "plain_file").write_text("")
    cache = tmp_path / "plain_file" if fault == "a file" else tmp_path / "plain_file" / "cache"
    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation")
    if setting == "solo.cache_dir":
        overrides.append(f"solo.cache_dir={cache}")
    else:
        monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(cache))
    why = "is a file, not a folder" if fault == "a file" else r"cannot be written \(Not a directory\)"
    with pytest.raises(OSError, match=rf"The solo cache {cache} \({setting}\) {why}: point {setting} at a writable folder\."):
        experiment_from_overrides(overrides)


def test_the_default_cache_names_the_variable_to_set(tmp_path, monkeypatch):
    from benchmarl_mates.prerequisites.cache import check_cache_dir

    (tmp_path / "plain_file").write_text("")
    with pytest.raises(OSError, match=r"\(the default cache\) is a file, not a folder: set BENCHMARL_MATES_CACHE \(or solo.cache_dir\) to a writable folder"):
        check_cache_dir(tmp_path / "plain_file", "the default cache", "solo")


def test_stale_scratch_folders_of_any_entry_are_cleared(tmp_path, capsys):
    run = solo_run(tmp_path, cache=tmp_path / "cache")
    run.checkpoint()
    other = run.cache_dir / "expert" / "another-key.tmpsomehost_999999999"  # a dead local process? no: another host
    dead = run.cache_dir / "solo" / f"some-other-key.tmp{__import__('socket').gethostname()}_999999999"
    for folder in (other, dead):
        folder.mkdir(parents=True)
    run.checkpoint()  # a lookup of another entry
    assert not dead.exists() and other.exists()  # another host's is kept while it is recent
    assert f"removed {dead}: the scratch folder of a run that is gone" in capsys.readouterr().out


def test_a_model_checkpoint_of_another_task_names_model_checkpoint(tmp_path):
    checkpoint = solo_run(tmp_path, cache=tmp_path / "other", n_lidar_rays=8).checkpoint()
    with pytest.raises(CheckpointError, match=r"Point model.checkpoint at a checkpoint of this task's single-agent counterpart"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"model.checkpoint={checkpoint}"))


def test_a_users_unreadable_checkpoint_is_told_to_point_elsewhere_not_to_delete_it(tmp_path):
    bad = tmp_path / "mine" / "checkpoint_100.pt"
    bad.parent.mkdir()
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match=r"(is not a readable checkpoint|cannot be read as plain tensors).*: point solo.checkpoint at a readable BenchMARL .*, or leave it unset") as error:
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={bad}"))
    assert "delete" not in str(error.value)


@pytest.mark.parametrize("content,message", [
    (b"the weights the run was built on", r"is not a readable checkpoint \(IndexError"),  # torch.load's own, bare before
    (bytes(range(256)) * 8, r"cannot be read as plain tensors \(torch.load with weights_only=True: Unsupported operand \d+\)\. "
                            r"It is not read any other way, because that could run code from the file: point solo"),
    ("tensor", r"holds a Tensor, not a BenchMARL checkpoint \(a dict of states\): point solo.checkpoint elsewhere\.$"),
    ("folder", r"checkpoint_1.pt is a folder, not a checkpoint file: point solo.checkpoint elsewhere\.$"),
    ("dict", r"is not a BenchMARL experiment checkpoint \(no 'loss_<group>' entry among \['a'\]\): point solo"),
    ("code", r"cannot be read as plain tensors \(torch.load with weights_only=True: Unsupported global: GLOBAL "
             r"argparse.Namespace\)\. It is not read any other way, because that could run code from the file: point "
             r"solo.checkpoint elsewhere\.$"),
])
def test_a_file_torch_cannot_read_as_a_checkpoint_is_refused_in_one_line(tmp_path, content, message):
    """Whatever the file holds, one line naming it, what it is, and the fix; never torch's
    advice to load it with weights_only=False."""
    import argparse

    from benchmarl_mates.checkpoints import load_checkpoint

    path = tmp_path / "checkpoint_1.pt"
    if isinstance(content, bytes):
        path.write_bytes(content)
    elif content == "folder":
        path.mkdir()
    else:
        torch.save({"tensor": torch.zeros(3), "dict": {"a": 1}, "code": {"loss_agents": argparse.Namespace()}}[content], path)
    with pytest.raises(CheckpointError, match=message) as error:
        load_checkpoint(path, fix="point solo.checkpoint elsewhere")
    assert "weights_only` set to `False`" not in str(error.value) and "\n" not in str(error.value)


def _recorded_run(tmp_path):
    """The experiment folder of a MATES run's Hydra record (IPPO, Navigation), nothing trained:
    what the evaluator reads before it rebuilds a run."""
    folder = tmp_path / "run" / "experiment"
    (tmp_path / "run" / ".hydra").mkdir(parents=True)
    folder.mkdir()
    (tmp_path / "run" / ".hydra" / "overrides.yaml").write_text("- algorithm=ippo\n- task=vmas/navigation\n- model=mates\n")
    (tmp_path / "run" / ".hydra" / "hydra.yaml").write_text(
        "hydra:\n  job:\n    config_name: config\n  runtime:\n    choices:\n      algorithm: ippo\n      task: vmas/navigation\n")
    return folder


def test_the_evaluator_names_a_recorded_prerequisite_that_is_gone(tmp_path):
    from benchmarl_mates.evaluate import run_overrides

    folder = _recorded_run(tmp_path)
    (folder / "prerequisites.json").write_text(json.dumps({"solo": str(tmp_path / "gone.pt")}))
    with pytest.raises(CheckpointError, match=r"Checkpoint not found: .*gone.pt: it is the solo checkpoint this run was built on "
                                              r"\(recorded in .*prerequisites.json\); the run is rebuilt from it, so restore the file"):
        run_overrides(folder)


_REBUILT_FROM = (r"It is the solo checkpoint this run was built on \(recorded in .*prerequisites.json\); .*restore the "
                 r"file \(or train the run again\)\.$")
_UNREADABLE = r": restore it, or train the run again\.$"


@pytest.mark.parametrize("fault,message", [
    ("replaced", r"The solo checkpoint .*solo.pt is not the file .*prerequisites.json records \(sha256 \w{12}\.\.\. "
                 r"recorded, \w{12}\.\.\. now\): it was replaced or changed since\. " + _REBUILT_FROM),
    ("gone", r"The solo checkpoint .*solo.pt that .*prerequisites.json records is gone\. " + _REBUILT_FROM),
    ("a folder", r"The solo checkpoint .*solo.pt that .*prerequisites.json records is not a file\. " + _REBUILT_FROM),
    ("digest of no type", r"prerequisites.json cannot be read \(solo: its sha256 is None, not text\)" + _UNREADABLE),
    ("digest that is none", r"prerequisites.json cannot be read \(solo: its sha256 is 'notahash', not a sha256 "
                            r"\(64 hex digits\)\)" + _UNREADABLE),
    ("no path", r"prerequisites.json cannot be read \(solo: its path is None, not text\)" + _UNREADABLE),
    ("a list", r"prerequisites.json cannot be read \(a list, not a record of each input by name\)" + _UNREADABLE),
    ("digest in capitals", r"solo.pt is not a readable checkpoint"),
])
def test_the_evaluator_refuses_a_recorded_checkpoint_by_its_digest(tmp_path, fault, message):
    """A checkpoint recorded with its sha256 is compared before the run is rebuilt, by the same
    check as the solo cache's: other bytes under its name, a file gone or a folder in its place
    are refused naming the file, the record and the fix; a record edited by hand is refused as
    unreadable, not taken for a changed file; the right digest in capitals is the right digest
    (the file then fails as what it is, not a checkpoint)."""
    from benchmarl_mates.digests import ChangedInputError, file_record
    from benchmarl_mates.evaluate import run_overrides

    folder = _recorded_run(tmp_path)
    solo = tmp_path / "solo.pt"
    solo.write_bytes(b"the weights the run was built on")
    record = file_record(solo)
    edits = {"digest of no type": {"sha256": None}, "digest that is none": {"sha256": "notahash"},
             "no path": {"path": None}, "digest in capitals": {"sha256": record["sha256"].upper()}}
    written = [record] if fault == "a list" else {"solo": {**record, **edits.get(fault, {})}}
    (folder / "prerequisites.json").write_text(json.dumps(written))
    if fault == "replaced":
        solo.write_bytes(b"other weights, the same name")
    elif fault in ("gone", "a folder"):
        solo.unlink()
        if fault == "a folder":
            solo.mkdir()
    with pytest.raises(ChangedInputError if fault != "digest in capitals" else CheckpointError, match=message):
        run_overrides(folder)


@pytest.mark.parametrize("arguments,message", [
    (["--n-agents", "2", "2", "2"], "argument --n-agents: 2 given more than once; give each team size once"),
    (["--seed", "-1"], "argument --seed: must lie in [0, 2**32) (what numpy takes), got -1"),
    (["--seed", str(2**32)], "argument --seed: must lie in [0, 2**32) (what numpy takes), got 4294967296"),
    (["--device", "cuda:7"], "argument --device: cuda:7: this machine has"),
    (["--device", "gpu0"], "argument --device: 'gpu0' is not a torch device (e.g. cpu, cuda, cuda:1)"),
])
def test_the_evaluator_checks_its_arguments(arguments, message, capsys):
    from benchmarl_mates.evaluate import main

    with pytest.raises(SystemExit):
        main(["--overrides", "algorithm=ippo", "model=random", "task=vmas/navigation", *arguments])
    assert message in capsys.readouterr().err


def test_the_evaluator_refuses_an_out_that_is_a_file(tmp_path, capsys):
    from benchmarl_mates.evaluate import main

    (tmp_path / "results").write_text("")
    with pytest.raises(SystemExit):
        main(["--overrides", "algorithm=ippo", "model=random", "task=vmas/navigation", "--out", str(tmp_path / "results")])
    assert f"argument --out: {tmp_path / 'results'} is a file: give a folder for the results" in capsys.readouterr().err


def test_the_evaluator_refuses_a_folder_of_several_runs_naming_them(tmp_path, capsys):
    from benchmarl_mates.evaluate import main

    for run in ("first", "second"):
        (tmp_path / run / "checkpoints").mkdir(parents=True)
        (tmp_path / run / "checkpoints" / "checkpoint_600.pt").write_bytes(b"")
    with pytest.raises(SystemExit):
        main([str(tmp_path)])
    err = capsys.readouterr().err
    assert f"holds the checkpoints of 2 runs ({tmp_path / 'first'}, {tmp_path / 'second'}): give one run's folder or checkpoint" in err
    # a folder of many runs (a sweep's) names the first three and counts the rest
    for run in ("third", "fourth", "fifth"):
        (tmp_path / run / "checkpoints").mkdir(parents=True)
        (tmp_path / run / "checkpoints" / "checkpoint_600.pt").write_bytes(b"")
    with pytest.raises(SystemExit):
        main([str(tmp_path)])
    first_three = ", ".join(str(tmp_path / run) for run in ("fifth", "first", "fourth"))
    assert f"holds the checkpoints of 5 runs ({first_three} and 2 more): give one" in capsys.readouterr().err


@pytest.mark.parametrize("out,message", [
    ("a_file", "--out {out} is a file: give a folder for the runs and figures"),
    ("a_file/below", "--out {out} cannot be written (a file on its path, or no permission): give a writable folder"),
])
def test_the_reproduce_scripts_check_their_out_folder(tmp_path, out, message):
    import subprocess
    from pathlib import Path

    (tmp_path / "a_file").write_text("")
    script = Path(__file__).parents[1] / "reproduce" / "fig2.sh"
    done = subprocess.run(["bash", str(script), "--out", str(tmp_path / out)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and message.format(out=tmp_path / out) in done.stderr


# A reproduce job's record is the truth about the run: one job per run folder, settings
# compared on a rerun, damaged records refused and damaged checkpoints set aside.

def _job(tmp_path, *overrides):
    import os
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "benchmarl_mates.reproduce.job", "scale=ci", "algorithm=ippo", "task=vmas/navigation",
         f"reproduce.out={tmp_path / 'out'}", *overrides],
        cwd=tmp_path, capture_output=True, text=True, timeout=900, env=dict(os.environ),
    )


def _run_folder(tmp_path, model):
    return tmp_path / "out" / "runs" / "ci" / f"algorithm=ippo,model={model},task=vmas/navigation"


@pytest.fixture(scope="module")
def finished_solo_job(tmp_path_factory):
    """The out folder of one finished CI job (Solo, fig3, team size 2): each test reruns
    jobs on its own copy."""
    base = tmp_path_factory.mktemp("finished_job")
    done = _job(base, "model=solo", "reproduce.figure=fig3", "reproduce.team_sizes=[2]")
    assert done.returncode == 0, done.stderr[-2000:]
    return base / "out"


def _copy_of_job(finished_solo_job, tmp_path):
    """``tmp_path``'s copy of the finished job's out folder; its run folder."""
    shutil.copytree(finished_solo_job, tmp_path / "out")
    return _run_folder(tmp_path, "solo")


def test_a_run_folder_is_held_by_one_job_at_a_time(tmp_path):
    import fcntl

    folder = _run_folder(tmp_path, "solo")
    folder.mkdir(parents=True)
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        lock.write("pid 12345 on elsewhere since today")
        lock.flush()
        second = _job(tmp_path, "model=solo", "reproduce.figure=fig3")
    assert second.returncode == 1
    assert f"{folder} is being run by pid 12345 on elsewhere since today: this job stops" in second.stdout
    assert not (folder / "status.json").exists()  # it touched nothing
    # a lock whose job died is no lock: the finished job's lock file stays, and the next job
    # on its folder runs (test_a_finished_evaluation_rerun_with_other_sizes_is_done_again_not_skipped)


def test_a_finished_evaluation_rerun_with_other_sizes_is_done_again_not_skipped(tmp_path, finished_solo_job):
    import json

    folder = _copy_of_job(finished_solo_job, tmp_path)
    assert "pid" in (folder / ".lock").read_text()  # the finished job's: a lock whose job died holds nothing
    again = _job(tmp_path, "model=solo", "reproduce.figure=fig3", "reproduce.team_sizes=[2,4]", "reproduce.episodes=3")
    assert again.returncode == 0, again.stderr[-2000:]
    assert "train done before, skipped" in again.stdout
    assert ("team_sizes was done with other settings (sizes: [2] there, [2, 4] now, episodes: 2 there, 3 now): "
            "done again") in again.stdout
    results = json.loads((folder / "team_sizes.json").read_text())["metrics"]
    assert sorted(results) == ["2", "4"] and results["4"]["completion"]["n"] == 3
    status = json.loads((folder / "status.json").read_text())
    assert status["team_sizes_settings"] == {"sizes": [2, 4], "episodes": 3, "seed": 1000}
    assert len(status["team_sizes_machines"]) == 1  # the attempts at these settings, as its costs count them
    same = _job(tmp_path, "model=solo", "reproduce.figure=fig3", "reproduce.team_sizes=[2,4]", "reproduce.episodes=3")
    assert "team_sizes done before, skipped" in same.stdout


def test_a_run_record_cut_short_is_refused_not_overwritten(tmp_path):
    folder = _run_folder(tmp_path, "solo")
    folder.mkdir(parents=True)
    (folder / "status.json").write_text('{"state": "done", "train_done": tr')
    result = _job(tmp_path, "model=solo", "reproduce.figure=fig3")
    assert result.returncode == 1
    assert f"{folder / 'status.json'} cannot be read (JSONDecodeError" in result.stdout
    assert "Restore it, or delete it" in result.stdout
    assert (folder / "status.json").read_text() == '{"state": "done", "train_done": tr'


def test_a_damaged_resume_checkpoint_is_set_aside_and_costs_add_over_attempts(tmp_path):
    import json

    folder = _run_folder(tmp_path, "layers/mlp")
    first = _job(tmp_path, "model=layers/mlp", "reproduce.checkpoint_frames=600")
    assert first.returncode == 0, first.stderr[-2000:]
    (checkpoint,) = folder.rglob("checkpoint_*.pt")
    # as a kill mid-run leaves it: the record says running, with a killed attempt's cost, and
    # the checkpoint is cut short
    status = json.loads((folder / "status.json").read_text())
    status.update(state="running train", train_done=False, train_attempt={"wall_s": 100.0, "cpu_s": 50.0})
    (folder / "status.json").write_text(json.dumps(status))
    checkpoint.write_bytes(checkpoint.read_bytes()[:1000])
    again = _job(tmp_path, "model=layers/mlp", "reproduce.checkpoint_frames=600")
    assert again.returncode == 0, again.stderr[-2000:]
    aside = folder / f"{checkpoint.name}.damaged"
    assert "is not a readable checkpoint" in again.stdout and f"set aside as {aside}; the run starts again" in again.stdout
    assert aside.is_file()
    status = json.loads((folder / "status.json").read_text())
    assert status["train_done"] and status["train_attempts"] == 2 and status["train_wall_s"] > 100
    assert len(status["train_machines"]) == 2  # the killed attempt's and this one's
    assert status["damaged_checkpoints"] == [str(aside)]


def test_retraining_the_solo_phase_leaves_the_runs_built_on_the_earlier_one_evaluable(tmp_path, monkeypatch,
                                                                                        trained_cache):
    import json

    from pathlib import Path

    from benchmarl_mates.evaluate import evaluate_team_sizes, latest_checkpoint, run_overrides

    _copy_of(trained_cache, tmp_path)  # the earlier solo phase: a private cache's one entry
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    first = _job(tmp_path, "model=mates")
    assert first.returncode == 0 and "solo phase reused" in first.stdout, first.stdout[-2000:]
    mates = _run_folder(tmp_path, "mates")
    experiment = next(p.parent for p in mates.rglob("prerequisites.json"))
    earlier = json.loads((experiment / "prerequisites.json").read_text())["solo"]["path"]
    retrained = _job(tmp_path, "model=solo", "solo.retrain=true")
    assert retrained.returncode == 0, retrained.stderr[-2000:]
    assert "trained again: the earlier run (" in retrained.stdout and "stay there for the runs built on them" in retrained.stdout
    solo = tmp_path / "out" / "runs" / "ci" / "algorithm=ippo,model=solo,solo.retrain=true,task=vmas/navigation"
    later = json.loads(next(solo.rglob("prerequisites.json")).read_text())["solo"]["path"]
    assert later != earlier and Path(earlier).is_file() and Path(later).is_file()
    overrides, config_name = run_overrides(experiment)
    results = evaluate_team_sizes(overrides, latest_checkpoint(experiment), [2], 2, seed=1000, config_name=config_name)
    assert results["metrics"][2]["completion"]["n"] == 2


def test_the_solo_cache_key_is_what_decides_the_solo_policy(tmp_path):
    # one training under one key: what changes nothing with one agent, or under an algorithm
    # of one action type, is written as what the run does; what changes the policy still splits
    import dataclasses

    def key(run, **experiment):
        return dataclasses.replace(run, experiment_config=dataclasses.replace(run.experiment_config, **experiment)).key()

    ippo, iql = solo_run(tmp_path), solo_run(tmp_path, algorithm="iql")
    assert key(ippo, share_policy_params=False) == key(ippo, share_policy_params=True)
    assert key(iql, prefer_continuous_actions=True) == key(iql, prefer_continuous_actions=False)  # IQL acts discrete
    assert key(ippo, prefer_continuous_actions=True) != key(ippo, prefer_continuous_actions=False)
    assert key(ippo, lr=1e-3) != key(ippo, lr=5e-5)
    # the evaluations matter only where they pick the checkpoint (solo.select=best)
    assert key(ippo, evaluation_interval=1200) == key(ippo, evaluation_interval=600)
    best = dataclasses.replace(ippo, select="best")
    assert key(best, evaluation_interval=1200) != key(best, evaluation_interval=600)
    critic = dataclasses.replace(ippo, algorithm_config=dataclasses.replace(ippo.algorithm_config, share_param_critic=False))
    assert critic.key() == ippo.key()


# A user's own task (README, "Your own task"): each mistake in its neighbour mask and in its
# plugin's naming stops the run before anything trains, with the profile field or the
# declaration that fixes it (the check command's own cases are in test_check.py).
def test_the_same_mask_checks_stop_a_run_before_it_trains(tmp_path, monkeypatch):
    from benchmarl_mates.tasks import vmas

    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.zeros(12, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"TaskProfile.neighbours gave a mask of shape \[12\], the per-agent observation has \[18\]"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation"))
    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.zeros(shape, dtype=torch.bool))
    with pytest.raises(ValueError, match=r"TaskProfile.neighbours marks no feature as N_i"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation"))
    assert not (tmp_path / "cache").exists() or not list((tmp_path / "cache").rglob("*.pt"))


def test_a_plugins_mask_one_position_off_stops_a_mates_run_before_it_trains(tmp_path, monkeypatch, capsys):
    # a plugin's task (here Navigation, taken as not shipped) gets the whole-episode check
    # before every run, not only under the Solo baseline; the shipped tasks' masks are tested here
    from benchmarl_mates.prerequisites import step
    from benchmarl_mates.tasks import vmas

    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(step, "SHIPPED_TASKS", frozenset())
    monkeypatch.setattr(vmas, "_trailing", lambda shape, start: torch.arange(shape[-1]) >= start - 1)
    with pytest.raises(ValueError, match=r"counterpart's N_i is not constant over 100-step episodes"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation"))
    assert not (tmp_path / "cache").exists() or not list((tmp_path / "cache").rglob("*.pt"))
    monkeypatch.undo()
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation"))
    assert ("vmas/navigation's single-agent counterpart: one agent, the team's observation and actions, N_i where "
            "the profile says (checked)") in capsys.readouterr().out


@pytest.mark.parametrize("changes, message", [
    ({"name": "vmas/other"}, r"name='vmas/other' is not its task's BenchMARL name 'vmas/navigation'"),
    ({"task": "vmas/navigation"}, r"task='vmas/navigation' is not a BenchMARL Task enum member"),
    ({"profile": {}}, r"profile=\{\} is not a benchmarl_mates.tasks.profile.TaskProfile"),
    ({"defaults": {"max_steps": 100}}, r"its defaults have no 'n_agents' \(the profile's team_key\)"),
])
def test_a_declaration_that_cannot_work_is_refused_with_its_source(changes, message):
    from benchmarl.environments import VmasTask

    fields = {"name": "vmas/navigation", "task": VmasTask.NAVIGATION, "defaults": {"n_agents": 3},
              "profile": NAVIGATION_PROFILE, **changes}
    with pytest.raises(TaskPluginError, match=r"The benchmarl_mates.tasks plugin 'mine' \(m:T\): " + message):
        MatesTask(**fields).check("'mine' (m:T)")


class _EntryPoint:
    """An entry point of the ``benchmarl_mates.tasks`` group, as importlib gives it."""

    def __init__(self, name, declared, value="users_package:TASK"):
        self.name, self.value, self.dist, self._declared = name, value, None, declared

    def load(self):
        return self._declared


def _declared(**changes):
    from benchmarl.environments import VmasTask

    fields = {"name": "vmas/dispersion", "task": VmasTask.DISPERSION, "defaults": {}, "profile": NAVIGATION_PROFILE,
              "extends": True, **changes}
    return MatesTask(**fields)


def _load(monkeypatch, *declared):
    from benchmarl.environments import task_config_registry

    from benchmarl_mates.tasks import plugins
    from benchmarl_mates.tasks.registry import SHIPPED_TASKS

    monkeypatch.setattr(plugins, "REGISTERED", {})
    monkeypatch.setattr(plugins, "entry_points", lambda group: [_EntryPoint(f"p{i}", d) for i, d in enumerate(declared)])
    return plugins.load_task_plugins(task_config_registry, shipped=SHIPPED_TASKS)


@pytest.mark.parametrize("changes, message", [
    # this package's own task: never replaced, extends or not
    ({"name": "vmas/navigation", "task": "NAVIGATION"},
     r"names task 'vmas/navigation', which benchmarl-mates ships with its own profile: a plugin cannot replace it"),
    # BenchMARL's: only on purpose
    ({"extends": False, "defaults": {"n_agents": 4}},
     r"names task 'vmas/dispersion', which BenchMARL has already: give your task a name of its own, or, .* extends=True"),
    ({"defaults": {"n_agents": 7}},
     r"with extends=True, and defaults that differ from BenchMARL's: n_agents=7 \(BenchMARL's 4\)\. An extended task keeps "
     r"BenchMARL's yaml"),
    ({"defaults": {"n_agents": 4, "n_lidar_rays": 12}},
     r"with extends=True, and fields BenchMARL's config of it lacks: \['n_lidar_rays'\]"),
    ({"name": "vmas/crowded_navigation2", "task": "CROWDED"},
     r"names task 'vmas/crowded_navigation2', with extends=True, but BenchMARL has no such task: drop extends"),
])
def test_a_plugin_never_silently_replaces_or_half_applies_a_task(monkeypatch, changes, message):
    from benchmarl.environments import Task, VmasTask

    if changes.get("task") == "NAVIGATION":
        changes["task"] = VmasTask.NAVIGATION
    if changes.get("task") == "CROWDED":
        changes["task"] = Task("CrowdedTask2", {"CROWDED_NAVIGATION2": None}).CROWDED_NAVIGATION2
        changes["task"].__class__.env_name = staticmethod(lambda: "vmas")
    with pytest.raises(TaskPluginError, match=message):
        _load(monkeypatch, _declared(**changes))


def test_a_plugin_that_extends_a_benchmarl_task_gives_it_a_profile_and_keeps_its_yaml(monkeypatch):
    from benchmarl.environments import VmasTask

    (loaded,) = _load(monkeypatch, _declared(defaults={"n_agents": 4}))
    assert loaded.task is VmasTask.DISPERSION and loaded.extends


def test_a_plugin_module_importing_this_package_first_is_loaded_by_the_next_registration(monkeypatch):
    # importing the plugin's module before benchmarl_mates: it is mid-import when this package
    # registers, so it is left for the next register(), not failed as a circular import
    import types
    from importlib.machinery import ModuleSpec

    module = types.ModuleType("users_package")
    module.__spec__ = ModuleSpec("users_package", None)
    module.__spec__._initializing = True
    monkeypatch.setitem(sys.modules, "users_package", module)
    assert _load(monkeypatch, _declared(defaults={})) == []
    module.__spec__._initializing = False
    assert [t.name for t in _load(monkeypatch, _declared(defaults={}))] == ["vmas/dispersion"]


@pytest.mark.parametrize("arguments, message", [
    (["--worker", "2", "--workers", "2"], "--worker 2: must be a whole number in [0, --workers) = [0, 2)"),
    (["--worker", "-1"], "--worker -1: must be a whole number in [0, --workers) = [0, 1)"),
    (["--workers", "0"], "--workers 0: must be a whole number >= 1"),
    (["--workers"], "--workers needs a value (see --help)"),
    (["--cells", "nope"], "--cells: unknown cell 'nope'"),
    (["--frobnicate"], "unknown option '--frobnicate' (see --help)"),
])
def test_the_lane_refuses_bad_arguments_before_it_runs_anything(tmp_path, arguments, message):
    import subprocess
    from pathlib import Path

    # a venv that would fail loudly if anything ran: the refusal comes first
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").write_text("#!/bin/sh\necho ran >> \"$(dirname \"$0\")/ran\"; exit 1\n")
    (venv / "bin" / "python").chmod(0o755)
    (venv / "package_commit").write_text("abc123\n")
    script = Path(__file__).parents[1] / "reproduce" / "lane.sh"
    done = subprocess.run(["bash", str(script), "--venv", str(venv), "--out", str(tmp_path / "out"),
                           "--repo", str(tmp_path / "repo"), *arguments],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and message in done.stderr, (done.returncode, done.stderr)
    assert not (venv / "bin" / "ran").exists() and not (tmp_path / "out").exists()


@pytest.mark.parametrize("record, message", [
    ({"state": "done", "train_done": "no"}, "'train_done' is 'no', not bool"),
    ({"state": "done", "train_done": True}, "it records train done but holds no experiment, trained"),
    ({"state": "done", "train_attempts": True}, "'train_attempts' is True, not int"),
    ({"state": "done", "trained_on": "x"}, "'trained_on' is no field of a run's record"),
    (["done"], "a list, not a record"),
])
def test_a_run_record_is_read_against_its_schema_not_trusted(tmp_path, record, message):
    import json

    import re

    from benchmarl_mates.reproduce.job import read_status, StatusError

    (tmp_path / "status.json").write_text(json.dumps(record))
    with pytest.raises(StatusError, match=re.escape(message) + ".*Restore it, or delete it"):
        read_status(tmp_path)


OUTSIDE_FAULTS = '''
import torch
from torch import nn


def float64():
    return nn.Sequential(nn.Linear(18, 4)).double()


def nan_weights():
    network = nn.Linear(18, 4)
    with torch.no_grad():
        network.bias.fill_(float("nan"))
    return network


def raising():
    raise FileNotFoundError("weights.pt is not there")


class NanAwayFromZero(nn.Module):
    """Finite on an input of zeros only: what a probe of zeros alone lets through."""

    def __init__(self):
        super().__init__()
        self.linear = nn.Linear(18, 4)

    def forward(self, x):
        return self.linear(x) * torch.where(x.abs().sum(-1, keepdim=True) > 0, float("nan"), 1.0)


def nan_away_from_zero():
    return NanAwayFromZero()
'''


@pytest.mark.parametrize("factory,message", [
    ("float64", r"solo.policy=outside_faults:float64 holds float64 tensors \('0.weight' and 1 more\), but the run computes "
                r"in float32: convert the module \(module.float\(\)\)"),
    ("nan_weights", r"solo.policy=outside_faults:nan_weights gives non-finite outputs \(\[nan, .*\) on an input of zeros "
                    r"of shape \[1, 18\]: check its weights"),
    ("nan_away_from_zero", r"solo.policy=outside_faults:nan_away_from_zero gives non-finite outputs \(\[nan, .*\) on 8 "
                           r"inputs of shape \[1, 18\] drawn from a standard normal: check its weights and its forward"),
    ("raising", r"solo.policy=outside_faults:raising: the factory raised FileNotFoundError: weights.pt is not there\. "
                r"Fix the factory"),
])
def test_an_outside_network_that_cannot_run_frozen_is_refused_naming_the_setting(tmp_path, untouched, monkeypatch,
                                                                                   factory, message):
    """Third-party words wrapped, and the outside module checked where it is built: its dtype,
    its outputs (finite, in eval mode), its factory's own exception."""
    (tmp_path / "outside_faults.py").write_text(OUTSIDE_FAULTS)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "outside_faults", raising=False)
    with pytest.raises(ValueError, match=message):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.policy=outside_faults:{factory}"))


def test_a_cache_entry_whose_checkpoint_was_replaced_under_its_name_is_refused(tmp_path, trained_cache, monkeypatch):
    """Inputs known by their content: the entry's checkpoint replaced by another of the same
    name and shapes (another seed's weights) is not reused as the recorded run."""
    run = _copy_of(trained_cache, tmp_path)
    checkpoint = run.cached_checkpoint()
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    name = next(k for k in state["loss_agents"] if k.endswith("weight"))
    state["loss_agents"][name] = state["loss_agents"][name] + 1.0
    torch.save(state, checkpoint)
    before = _checkpoints_under(tmp_path / "cache")
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    (tmp_path / "run").mkdir()
    with pytest.raises(CheckpointError, match=r"The solo checkpoint .*checkpoint_1200.pt is not the file its record .*run.json "
                                              r"records \(sha256 .* recorded, .* now\): it was replaced or changed since. "
                                              r"The solo cache entry .* train it again with solo.retrain=true"):
        experiment_from_overrides(ci_overrides(tmp_path / "run", "mates"))
    assert _checkpoints_under(tmp_path / "cache") == before  # nothing trained in its place


def test_a_record_without_a_digest_is_not_trusted(tmp_path, trained_cache, monkeypatch):
    import json

    run = _copy_of(trained_cache, tmp_path)
    record = json.loads((run.folder / "run.json").read_text())
    del record["checkpoint_sha256"]
    (run.folder / "run.json").write_text(json.dumps(record))
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "cache"))
    (tmp_path / "run").mkdir()
    with pytest.raises(CheckpointError, match=r"run.json records its solo checkpoint .* without a sha256 \(written by an "
                                              r"earlier version\), so its content cannot be compared with what is read now. "
                                              r"The solo cache entry"):
        experiment_from_overrides(ci_overrides(tmp_path / "run", "mates"))


def test_the_evaluator_never_trains_a_solo_phase_the_run_does_not_record(tmp_path, monkeypatch):
    """A run rebuilt (the evaluator, the inspection) whose prerequisites.json is gone, with an
    empty cache: its solo phase is refused, not trained."""
    from benchmarl_mates.evaluate import rebuilt_run
    from benchmarl_mates.prerequisites.run import TrainingForbidden

    checkpoint = tmp_path / "run" / "experiment" / "checkpoints" / "checkpoint_1200.pt"  # no prerequisites.json beside
    checkpoint.parent.mkdir(parents=True)
    (tmp_path / "scratch").mkdir()
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", str(tmp_path / "empty_cache"))
    with pytest.raises(TrainingForbidden, match=r"The solo run .* is not in the cache, and rebuilding the run of .* trains "
                                                r"nothing: its prerequisites.json \(in .*\) names no such checkpoint; restore"):
        rebuilt_run(ci_overrides(tmp_path / "scratch", "solo"), "config", checkpoint)
    assert _checkpoints_under(tmp_path / "empty_cache") == []


def test_the_evaluator_takes_an_outside_policy_by_its_recorded_content(tmp_path, monkeypatch):
    """``solo.policy`` given relative: recorded absolute, so the evaluator finds it from another
    folder; replaced afterwards: refused, not evaluated as the run."""
    import os
    import subprocess

    from torch import nn

    from benchmarl_mates.digests import ChangedInputError
    from benchmarl_mates.evaluate import evaluate_team_sizes, latest_checkpoint, run_overrides

    def save(seed):
        torch.manual_seed(seed)
        network = nn.Sequential(nn.Linear(18, 32), nn.Tanh(), nn.Linear(32, 4))
        torch.jit.save(torch.jit.script(network), tmp_path / "actor.pt")

    save(0)
    run = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "task=vmas/navigation", "experiment=ci",
                    "model=mates", "solo.policy=actor.pt", f"hydra.run.dir={run}"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=900, env=dict(os.environ))
    checkpoint = latest_checkpoint(run)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    overrides, config_name = run_overrides(checkpoint.parent.parent)
    assert f"solo.policy='{tmp_path / 'actor.pt'}'" in overrides
    results = evaluate_team_sizes(overrides, checkpoint, [2], 1, seed=1000, config_name=config_name)
    assert results["metrics"][2]["completion"]["n"] == 1
    save(1)  # the same name, other weights
    with pytest.raises(ChangedInputError, match=r"solo.policy \(.*actor.pt\) is not what the run was built on \(sha256 .* "
                                                r"in .*prerequisites.json, .* now\): it was replaced or changed since"):
        evaluate_team_sizes(overrides, checkpoint, [2], 1, seed=1000, config_name=config_name)


def test_a_solo_setting_for_a_method_without_a_solo_network_is_refused_by_a_run(tmp_path, untouched):
    """A run given solo.* that nothing of it reads is refused before training (a sweep that
    sets it for every method is said so instead: tests/test_plan.py)."""
    with pytest.raises(ValueError, match=r"^solo.select=best: nothing in this run reads it \(no solo phase or solo "
                                         r"checkpoint is read: Adapter-only loads no solo weights\), so it would change "
                                         r"nothing. Drop it.$"):
        experiment_from_overrides(ci_overrides(tmp_path, "adapter_only", "vmas/navigation", "solo.select=best"))


@pytest.mark.parametrize("changes,message", [
    ({"figure": "fig5"}, r"reproduce.figure='fig5': must be one of fig2, fig3, fig4, gpu_cell"),
    ({"threads": 0}, r"reproduce.threads=0: must be a whole number >= 1"),
    ({"team_sizes": [0]}, r"reproduce.team_sizes=\[0\]: must be distinct whole numbers >= 1"),
    ({"episodes": 0}, r"reproduce.episodes=0: must be a whole number >= 1"),
    ({"figuer": "fig3"}, r"reproduce has no option figuer: its options are figure, .*\(conf/reproduce.yaml\)"),
])
def test_a_reproduce_option_is_checked_before_any_step(changes, message):
    from benchmarl_mates.reproduce.job import check_reproduce

    node = {"figure": "fig3", "out": "out", "scale": "ci", "threads": 1, "checkpoint_frames": 0, "episodes": 30,
            "team_sizes": None, **changes}
    with pytest.raises(ValueError, match=message):
        check_reproduce(node)


def test_every_figure_label_a_script_passes_is_one_the_job_takes():
    """The labels are read from the scripts themselves (``sweep``/``run_sweep`` calls and
    ``reproduce.figure=``), so a new script's label cannot be refused only in the slow suite."""
    from pathlib import Path
    from benchmarl_mates.reproduce.job import FIGURE_STEPS

    scripts = sorted((Path(__file__).resolve().parents[1] / "reproduce").glob("*.sh"))
    labels = {label for script in scripts for label in re.findall(
        r"(?:^\s*(?:run_)?sweep |reproduce\.figure=)([a-z][a-z0-9_]*)", script.read_text(), re.MULTILINE)}
    assert {"fig2", "fig3", "fig4", "gpu_cell"} <= labels  # the reading finds what is there
    assert labels <= set(FIGURE_STEPS), sorted(labels - set(FIGURE_STEPS))


def test_a_rerun_with_a_refused_team_size_leaves_the_finished_evaluation_done(tmp_path, finished_solo_job):
    import json

    folder = _copy_of_job(finished_solo_job, tmp_path)
    before = json.loads((folder / "status.json").read_text())
    rerun = _job(tmp_path, "model=solo", "reproduce.figure=fig3", "reproduce.team_sizes=[0]")
    assert rerun.returncode == 1 and "[reproduce] reproduce.team_sizes=[0]: must be distinct whole numbers" in rerun.stderr
    assert json.loads((folder / "status.json").read_text()) == before  # nothing marked undone


def test_a_plugins_metric_profile_is_checked_before_its_solo_phase(tmp_path, untouched, monkeypatch):
    """A run checks what the check command checks: a task that is not shipped gets its
    profile's metrics computed on random team episodes before anything trains."""
    import dataclasses

    from benchmarl_mates.prerequisites import step
    from benchmarl_mates.tasks import registry

    profile = dataclasses.replace(registry.PROFILES["vmas/navigation"], lower_is_better=("steps",))
    monkeypatch.setitem(registry.PROFILES, "vmas/navigation", profile)
    monkeypatch.setattr(step, "SHIPPED_TASKS", ())  # as a plugin's task
    with pytest.raises(ValueError, match=r"TaskProfile.lower_is_better names \['steps'\], which episode_metrics does not give"):
        experiment_from_overrides(ci_overrides(tmp_path))


def test_the_aggregate_never_pools_runs_of_other_task_settings():
    """Seed-0 runs trained with 3 and with 5 agents are two cells, not one "MATES, seed 0";
    a run given 3 and one that composed 3 by default are one; a setting every run of a cell
    shares names nothing."""
    from omegaconf import OmegaConf

    from benchmarl_mates.reproduce.aggregate import Run, name_differing_settings

    def run(agents, composed):
        made = Run.__new__(Run)  # only what a cell's and a method's names read
        made.algorithm, made.task, made.budget, made.settings_named = "ippo", "vmas/navigation", "", ""
        made.base_method, made.adapter_start, made.read_settings, made.method_named, made.written = "MATES", [], {}, [], {}
        made.task_settings = {"task.n_agents": agents} if agents else {}
        made.config = OmegaConf.create({"task": {"n_agents": composed}})
        return made

    three, five, again, default = run("3", 3), run("5", 5), run("3", 3), run(None, 3)
    name_differing_settings([three, five, again, default])
    assert three.cell == again.cell == default.cell == "IPPO vmas/navigation, task.n_agents=3"
    assert five.cell == "IPPO vmas/navigation, task.n_agents=5"
    alike = [run("8", 8), run("8", 8)]
    name_differing_settings(alike)
    assert {r.cell for r in alike} == {"IPPO vmas/navigation"}


def test_the_aggregate_names_a_cut_results_file(tmp_path):
    from benchmarl_mates.reproduce.aggregate import _read_json

    cut = tmp_path / "team_sizes.json"
    cut.write_text('{"metrics": {"2": {')
    with pytest.raises(ValueError, match=r"team_sizes.json cannot be read \(.*\): it was cut or changed by hand; run the "
                                         r"run's step again"):
        _read_json(cut)


def test_the_evaluator_names_a_run_folder_missing_its_hydra_files(tmp_path):
    from benchmarl_mates.evaluate import run_overrides

    folder = tmp_path / "run" / "experiment"
    (tmp_path / "run" / ".hydra").mkdir(parents=True)
    folder.mkdir()
    (tmp_path / "run" / ".hydra" / "overrides.yaml").write_text("- algorithm=ippo\n")
    with pytest.raises(FileNotFoundError, match=r"\.hydra lacks hydra.yaml \(Hydra writes it beside "
                                                r"overrides.yaml\): restore them"):
        run_overrides(folder)


@pytest.mark.parametrize("extra,message,cannot", [
    (["experiment.loggers=[csv]"], r"experiment.render=true with experiment.loggers=\['csv'\]: the csv logger writes its "
                                   r"video through torchvision.io.write_video, .*else experiment.render=false, or "
                                   r"experiment=mates",
     lambda: not hasattr(__import__("torchvision.io").io, "write_video")),
])
def test_benchmarls_own_defaults_that_cannot_run_here_are_refused_before_training(tmp_path, untouched, extra, message, cannot):
    """README's Classic MARL row on BenchMARL's experiment defaults, in the pinned environment."""
    if not cannot():
        pytest.skip("this environment can run it")
    overrides = [o for o in ci_overrides(tmp_path, "layers/mlp") if not o.startswith("experiment=")]
    with pytest.raises(ValueError, match=message):
        experiment_from_overrides([*overrides, "experiment=base_experiment", *extra])


def test_an_empty_cache_variable_is_refused_not_read_as_the_working_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("BENCHMARL_MATES_CACHE", "")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(OSError, match=r"BENCHMARL_MATES_CACHE is set but empty, which would put the cache in the folder each "
                                      r"run starts in: unset it"):
        experiment_from_overrides(ci_overrides(tmp_path))
    assert _checkpoints_under(tmp_path) == []


def test_a_critic_weighted_by_zero_is_said_at_set_up(tmp_path, capsys):
    """algorithm.critic_coef=0 stays allowed (a shared encoder's actor-only gradient is a thing
    to study): the set-up says in one line that the critic never trains."""
    experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "algorithm=mappo",
                                           "algorithm.critic_coef=0"))
    assert ("algorithm.critic_coef=0.0 weights the critic's loss by 0: the critic never trains (its parameters, "
            "counted below, get no gradient)") in capsys.readouterr().out


def test_the_aggregate_marks_points_that_fewer_seeds_give_than_their_method_ran(tmp_path):
    """Seed 0 evaluated at 2, 4 and 8 agents, seed 1 at 2 and 4: the 8-agent point is seed 0's
    alone, listed under the table and in partial_points.txt, drawn hollow; the others are not."""
    import json

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from benchmarl_mates.reproduce import aggregate as agg

    def run(seed, sizes):
        folder = tmp_path / "runs" / f"seed={seed}"
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "overrides.yaml").write_text(f"- scale=ci\n- model=random\n- seed={seed}\n")
        (folder / ".hydra" / "hydra.yaml").write_text(json.dumps({"hydra": {"runtime": {"choices": {
            "algorithm": "ippo", "task": "vmas/navigation", "model": "random"}}}}))
        (folder / ".hydra" / "config.yaml").write_text(json.dumps({"experiment": {"max_n_frames": 1200}}))
        (folder / "experiment").mkdir()
        (folder / "experiment" / "random.json").write_text(json.dumps({"vmas": {"navigation": {"random": {"seed": {
            "step_0": {"step_count": 0, "return": [1.0], "steps_to_complete": [9.0]}}}}}}))
        (folder / "status.json").write_text(json.dumps({"experiment": str(folder / "experiment"), "train_done": True,
                                                       "team_sizes_done": True, "trained": False}))
        (folder / "team_sizes.json").write_text(json.dumps({"metrics": {
            str(n): {"steps_to_complete": {"values": [float(n + seed), float(n + seed + 1)]}} for n in sizes}}))

    run(0, [2, 4, 8])
    run(1, [2, 4])
    drawn = []
    real_plot = plt.Axes.plot

    def watched(self, *args, **kwargs):
        drawn.append((args, kwargs))
        return real_plot(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(plt.Axes, "plot", watched)
        table = agg.aggregate("fig4", tmp_path / "runs", tmp_path / "fig4").read_text()
    expected = "IPPO vmas/navigation | Random policy | steps_to_complete | 8: seeds [0] of [0, 1]"
    assert f"- {expected}" in table and "drawn hollow" in table
    assert (tmp_path / "fig4" / "partial_points.txt").read_text() == expected + "\n"
    hollow = [args for args, kwargs in drawn if kwargs.get("markerfacecolor") == "white"]
    assert hollow == [((8,), (8.5,))]
    # both seeds everywhere: nothing is listed, and a stale list is not left behind
    (tmp_path / "runs" / "seed=1" / "team_sizes.json").write_text(json.dumps({"metrics": {
        str(n): {"steps_to_complete": {"values": [float(n)]}} for n in (2, 4, 8)}}))
    table = agg.aggregate("fig4", tmp_path / "runs", tmp_path / "fig4").read_text()
    assert "fewer seeds" not in table and (tmp_path / "fig4" / "partial_points.txt").read_text() == ""


@pytest.mark.parametrize("case", list(BAD_OVERRIDES))
def test_the_check_refuses_each_bad_override_as_a_run_does(case, capsys):
    """The check command and a run refuse alike, in the same words (the run's plan)."""
    from benchmarl_mates import check

    overrides, message = BAD_OVERRIDES[case]
    task = [] if any(o.startswith("task=") for o in overrides) else ["task=vmas/navigation"]
    assert check.main([*task, "experiment=ci", *overrides]) == 1
    problem = capsys.readouterr().err.strip().splitlines()[-1]
    assert problem.startswith("[check] problem: ") and re.search(message, problem), problem


def _bad_input(tmp_path, case):
    """An input file a run refuses by what it holds: ``(override, the start of the sentence)``."""
    import pickle

    path = tmp_path / f"{case}.pt"
    if case == "foreign":
        torch.save({"weights": torch.zeros(3)}, path)
    elif case == "would_run_code":
        class Payload:
            def __reduce__(self):
                return (open, (str(tmp_path / "pwned"), "w"))

        path.write_bytes(pickle.dumps({"loss_agents": Payload()}))
    elif case == "another_observation_size":
        path = solo_run(tmp_path, cache=tmp_path / "other", n_lidar_rays=8).checkpoint()
    return f"solo.checkpoint={path}"


@pytest.mark.parametrize("case", ["missing", "foreign", "would_run_code", "another_observation_size"])
def test_the_check_refuses_each_bad_input_file_as_a_run_does_in_its_sentence(tmp_path, case, capsys):
    """The check builds the run with training off, so a file a run refuses by its content is
    refused by the check too, in the run's own sentence (it printed "all checks passed")."""
    from benchmarl_mates import check

    given = _bad_input(tmp_path, case)
    with pytest.raises(CheckpointError) as refused:
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", given))
    capsys.readouterr()
    assert check.main(["task=vmas/navigation", "experiment=ci", given]) == 1
    problem = capsys.readouterr().err.strip().splitlines()[-1]
    assert problem == f"[check] problem: {str(refused.value).splitlines()[0]}"
    assert not (tmp_path / "pwned").exists()


def test_the_check_says_a_solo_phase_a_run_would_train_and_trains_nothing(tmp_path, capsys):
    from benchmarl_mates import check

    cache = tmp_path / "empty_cache"
    assert check.main(["task=vmas/navigation", "experiment=ci", f"solo.cache_dir={cache}"]) == 0
    out = capsys.readouterr().out
    assert "[check] note: The solo run " in out and ("is not in the cache, and the check trains nothing: a run of these "
                                                     "overrides trains it first") in out
    assert "[check] all checks passed" in out and not cache.exists()
