"""The plan of a run (``benchmarl_mates/plan.py``): what a run reads is decided once, before
anything trains, and the run, the check, the evaluator and the aggregate read that decision."""
import shutil
from pathlib import Path

import pytest

from benchmarl_mates import check, evaluate
from benchmarl_mates.compose import compose_config, experiment_from_overrides
from benchmarl_mates.plan import plan_of
from benchmarl_mates.reproduce.aggregate import finished_runs
from conftest import ci_overrides

ISAC_DISCOVERY = Path(__file__).resolve().parents[1] / "reproduce" / "measured" / "long_isac_discovery" / "runs"
SOLO_BUDGET = "solo.select=best_headline,task.n_agents=8,task=vmas"

#: overrides a run refuses before training -> the start of its one line; the check says the same
REFUSED = {
    # the check passed these, a run refused them
    "the_actors_head_under_ippo": (["model=mates", "model.train_head=true"],
                                   "model.train_head=true: it means something only under IQL, VDN and QMIX"),
    "a_warm_up_of_part_of_a_batch": (["model=mates", "algorithm=mappo", "algorithm.critic_warmup_frames=1000000"],
                                     "algorithm.critic_warmup_frames=1000000 holds the actor"),
    "a_misspelt_pegmarl_option": (["model=pegmarl", "+pegmarl.etaa=1"], "pegmarl has no option etaa"),
    "a_misspelt_selection": (["model=mates", "solo.select=bestt"], "solo.select must be one of"),
    # a method with no trained weights of its own never takes an outside file's
    **{f"an_outside_policy_for_{model}": ([f"model={model}", "solo.policy=/x/actor.pt"],
                                          f"solo.policy=/x/actor.pt: nothing in this run reads it ({label} has no "
                                          "trained weights of its own")
       for model, label in (("frozen_random", "Frozen random backbone"), ("random", "Random policy"),
                            ("pegmarl", "PegMARL"))},
    # solo-phase settings where no solo phase runs
    "a_selection_beside_a_checkpoint": (["model=mates", "solo.checkpoint=/x/c.pt", "solo.select=best"],
                                        "solo.select=best: nothing in this run reads it (solo.checkpoint=/x/c.pt is "
                                        "the solo policy, so no solo phase runs)"),
    "a_retrain_for_a_method_without_solo_weights": (["model=adapter_only", "solo.retrain=true"],
                                                    "solo.retrain=true: nothing in this run reads it (no solo phase "
                                                    "runs: Adapter-only loads no solo weights)"),
    "a_retrain_where_every_model_has_its_checkpoint": (
        ["model=mates", "model.checkpoint=/x/a.pt", "critic_model.checkpoint=/x/c.pt", "solo.retrain=true"],
        "solo.retrain=true: nothing in this run reads it (no solo phase runs: every model that loads solo weights "
        "was given its checkpoint)"),
}


@pytest.mark.parametrize("overrides, line", REFUSED.values(), ids=REFUSED)
def test_the_check_and_a_run_refuse_alike_in_the_same_words(overrides, line, tmp_path, capsys):
    assert check.main(["task=vmas/navigation", "experiment=ci", *overrides]) == 1
    said = capsys.readouterr().err.strip().splitlines()[-1]
    assert said.startswith(f"[check] problem: {line}")
    with pytest.raises(ValueError) as refused:
        experiment_from_overrides(ci_overrides(tmp_path, *overrides[:1][0].split("=")[1:], "vmas/navigation",
                                               *overrides[1:]))
    assert said == f"[check] problem: {str(refused.value).splitlines()[0]}"
    assert not list(tmp_path.iterdir())  # refused before any run folder was made


def test_the_check_prints_the_notes_a_run_prints():
    """The option checks' lines (here: a critic weight of 0) are the check's notes too."""
    overrides = ["algorithm=ippo", "model=mates", "task=vmas/navigation", "algorithm.critic_coef=0"]
    plan = plan_of(compose_config(overrides))
    assert any("weights the critic's loss by 0" in note for note in plan.notes)


def test_a_sweep_gives_a_setting_to_every_method_and_only_the_readers_read_it():
    """A reproduce job is a sweep: Classic MARL given the solo budget is not refused, and its
    plan says nothing of it reads it; MATES' does."""
    common = ["scale=mini", "algorithm=isac", "task=vmas/discovery_lidar", "solo.select=best_headline"]
    classic = plan_of(compose_config([*common, "model=layers/mlp"], "reproduce"))
    mates = plan_of(compose_config([*common, "model=mates"], "reproduce"))
    assert not classic.reads("solo.select") and "loads no solo weights" in classic.unread()["solo.select"]
    assert mates.reads("solo.select") and mates.verdicts["solo.select"][0] == "the solo phase"
    assert classic.record()["options"]["solo.select"] == {"value": "best_headline", "read_by": None,
                                                         "unread": classic.unread()["solo.select"]}


def _copy_runs(tmp_path, *names):
    for name in names:
        sources = list(ISAC_DISCOVERY.glob(name))
        assert sources, name
        for source in sources:
            shutil.copytree(source, tmp_path / source.relative_to(ISAC_DISCOVERY))
    return tmp_path


def test_the_aggregate_names_a_method_by_the_settings_it_read_that_its_runs_do_not_share(tmp_path):
    """ISAC Discovery's lane gave every method its solo budget: Classic MARL read none of it,
    and names none; Solo's runs at 1.92M frames share it and are Solo; the one at 240k is a try."""
    runs = _copy_runs(tmp_path, "algorithm=isac,model=layers/*/*",
                      f"algorithm=isac,model=solo,seed=0,solo.experiment.max_n_frames=1920000,{SOLO_BUDGET}/*",
                      f"algorithm=isac,model=solo,seed=1,solo.experiment.max_n_frames=1920000,{SOLO_BUDGET}/*",
                      f"algorithm=isac,model=solo,seed=0,solo.experiment.max_n_frames=240000,{SOLO_BUDGET}/*")
    found = finished_runs(runs, "fig3")
    assert sorted((r.method, r.seed, r.is_try) for r in found) == [
        ("Classic MARL", 0, False), ("Classic MARL", 1, False), ("Classic MARL", 2, False),
        ("Solo", 0, False), ("Solo", 1, False), ("Solo (solo.experiment.max_n_frames=240000)", 0, True)]
    assert {r.cell for r in found} == {"ISAC vmas/discovery_lidar, 600,000 frames"}


def test_a_task_setting_given_and_one_left_at_the_same_value_are_one_cell(tmp_path):
    """The aggregate compares the values the runs composed, not the overrides as written."""
    runs = _copy_runs(tmp_path, f"algorithm=isac,model=mates,seed=[01],solo.experiment.max_n_frames=1920000,{SOLO_BUDGET}/*")
    (given,) = runs.glob("*seed=1*/*/.hydra/overrides.yaml")
    given.write_text("".join(line for line in given.read_text().splitlines(True) if "task.n_agents" not in line))
    found = finished_runs(runs, "fig3")
    assert [r.cell for r in found] == ["ISAC vmas/discovery_lidar, 600,000 frames"] * 2
    assert [r.method for r in found] == ["MATES", "MATES"]


def test_the_evaluator_given_overrides_trains_nothing(tmp_path, capsys):
    """README's own example door (``--overrides``) with no cached solo phase: refused, naming
    the command that makes it, and nothing trained into the cache."""
    cache = tmp_path / "cache"
    with pytest.raises(SystemExit):
        evaluate.main(["--overrides", "algorithm=ippo", "model=solo", "task=vmas/navigation", "experiment=ci",
                       f"solo.cache_dir={cache}", "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "is not in the cache, and the evaluator trains nothing: make it first with `python -m benchmarl.run " in err
    assert not list(cache.rglob("*.pt"))
