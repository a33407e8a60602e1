"""The grid: every method x every algorithm it runs under x every weight source (the solo
phase from the cache, a plain BenchMARL checkpoint, a TorchScript file and a factory, each
with and without ``solo.critic``). The plan is built from the composed job config, the
experiment from the plan's own configs, and one iteration trains. The plan's serialised
form is the same before and after (nothing edits a config the plan holds); every frozen
tensor is out of every optimizer and bit-equal after training; every trainable one is in
an optimizer at the learning rate the plan says for its network, and something trains
where the plan's method trains anything.

The default suite runs one row per method and every weight source under IPPO and ISAC;
``-m slow`` the rest of the grid."""
import json
import shutil

import pytest
import torch

from benchmarl.experiment import Experiment
from benchmarl.hydra_config import load_task_config_from_hydra

from benchmarl_mates.compose import compose_config
from benchmarl_mates.hydra_callbacks import check_job_task
from benchmarl_mates.losses import DESCRIPTIONS, NO_CRITIC, SOLO_CRITIC
from benchmarl_mates.methods import METHODS

from conftest import outside_networks

#: methods with trained weights of their own, which take every weight source
TAKES_WEIGHTS = ("mates", "mates_nh", "finetune", "solo", "solo_visible", "adapter_only")
#: the other methods read their own inputs alone (the solo phase, an expert)
OWN_INPUTS = ("random", "frozen_random", "pegmarl", "r2bc")
#: a weight source: (where the solo weights come from, whether solo.critic is given)
SOURCES = [("cache", None), ("plain", None), ("torchscript", True), ("torchscript", False), ("factory", True),
           ("factory", False)]
#: methods that train nothing (every policy tensor frozen, so their losses train nothing)
TRAINS_NOTHING = ("solo", "solo_visible", "random")


def _refused(method, algorithm, source, critic):
    """Cases a run refuses before training, each tested with its sentence elsewhere."""
    solo_critic = DESCRIPTIONS[algorithm].critic == SOLO_CRITIC
    return ((critic and not solo_critic)  # no solo critic is read: tests/test_plan.py
            or (method == "mates_nh" and critic is False)  # MATES-NH would be MATES: tests/test_plan.py
            or (source == "torchscript" and method == "finetune")  # a script computes with its own references
            or (source == "torchscript" and method == "mates" and critic))  # its head is not a module's layer


GRID = [(m, a, s, c) for m in TAKES_WEIGHTS for a in METHODS[m].algorithms for s, c in SOURCES
        if not _refused(m, a, s, c)] + [(m, a, "cache", None) for m in OWN_INPUTS for a in METHODS[m].algorithms]
DEFAULT = {("mates", "ippo", s, c) for s, c in SOURCES} | {("mates", "isac", s, c) for s, c in SOURCES} | {
    (m, "ippo", "cache", None) for m in (*TAKES_WEIGHTS, *OWN_INPUTS)} | {("frozen_random", "isac", "cache", None)}


def _overrides(tmp_path, outside, method, algorithm, source, critic):
    overrides = [f"algorithm={algorithm}", f"model={method}", "task=vmas/navigation", "experiment=ci",
                 f"experiment.save_folder={tmp_path}", "experiment.max_n_frames=600",  # one iteration
                 *(["experiment.prefer_continuous_actions=false"] if DESCRIPTIONS[algorithm].critic == NO_CRITIC
                   else [])]
    if source in ("torchscript", "factory"):
        given = outside_networks(outside, algorithm, source)
        overrides.append(f"solo.policy={given['actor']}")
        if critic:
            overrides.append(f"solo.critic={given['critic']}")
    elif source == "plain":  # the cache's checkpoint, copied where no run record is beside it: a user's own run
        cached = _run(tmp_path / "cache", overrides[:4] + overrides[5:] + [f"experiment.save_folder={tmp_path / 'cache'}"])
        plain = tmp_path / "plain" / "checkpoint_1200.pt"
        plain.parent.mkdir()
        shutil.copy(cached.algorithm.prerequisites["solo"], plain)
        overrides.append(f"solo.checkpoint={plain}")
    return overrides


def _run(folder, overrides):
    """The plan of ``overrides``' job; the experiment built from its configs (not trained)."""
    folder.mkdir(exist_ok=True)
    cfg = compose_config(overrides)
    plan = check_job_task(cfg)
    experiment = Experiment(task=load_task_config_from_hydra(cfg.task, cfg.hydra.runtime.choices.task),
                            algorithm_config=plan.algorithm_config, model_config=plan.built.model_config,
                            critic_model_config=plan.built.critic_model_config, seed=cfg.seed, config=plan.built.config)
    experiment.plan = plan
    return experiment


def _plain(record):
    return json.dumps(record, sort_keys=True, default=str)


@pytest.mark.parametrize("method,algorithm,source,critic", [
    pytest.param(*case, marks=() if case in DEFAULT else (pytest.mark.slow,),
                 id=f"{case[0]}-{case[1]}-{case[2]}{'' if case[3] is None else '+critic' if case[3] else '-critic'}")
    for case in GRID])
def test_a_run_builds_and_trains_what_its_plan_says(tmp_path, outside, method, algorithm, source, critic):
    experiment = _run(tmp_path, _overrides(tmp_path, outside, method, algorithm, source, critic))
    plan, before = experiment.plan, _plain(experiment.plan.record())
    loss = experiment.losses["agents"]
    start = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    assert _plain(plan.record()) == before, "a config the plan holds was edited by the run"
    rates, description = plan.rates(), DESCRIPTIONS[algorithm]
    network = {description.actor_loss: "actor", description.critic_loss: "critic"}
    optimized = {id(p): (name, group["lr"]) for name, optimizer in experiment.optimizers["agents"].items()
                 for group in optimizer.param_groups for p in group["params"]}
    trained = 0
    for name, param in loss.named_parameters():
        if not param.requires_grad:
            assert id(param) not in optimized, f"frozen {name} is in the {optimized.get(id(param))} optimizer"
            assert torch.equal(param, start[name]), f"frozen {name} changed"
            continue
        assert id(param) in optimized, f"trainable {name} is in no optimizer"
        loss_name, lr = optimized[id(param)]
        if loss_name in network:
            assert lr == rates[network[loss_name]], f"{name} trains at {lr}, the plan says {rates}"
        trained += not torch.equal(param, start[name])
    assert (trained == 0) == (method in TRAINS_NOTHING), f"{trained} tensors trained"
