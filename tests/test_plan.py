"""The plan of a run (``benchmarl_mates/plan.py``): what a run reads is decided once, before
anything trains, and the run, the check, the evaluator and the aggregate read that decision."""
import shutil
from pathlib import Path

import pytest

from benchmarl_mates import check, evaluate
from benchmarl_mates.compose import compose_config, experiment_from_overrides
from benchmarl_mates.plan import plan_of
from benchmarl_mates.reproduce.aggregate import finished_runs
import torch

from conftest import ci_overrides, solo_run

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
    # a key the model config has not: a TypeError deep in BenchMARL
    "a_model_option_that_does_not_exist": (["model=mates", "+model.foo=1"],
                                           "model.foo: the model (mates) has no such option: its options are backbone"),
    # refused before BenchMARL builds its evaluation environments (it died in VMAS's words)
    "no_evaluation_episodes": (["model=mates", "experiment.evaluation_episodes=0"],
                               "experiment.evaluation_episodes=0: must be a whole number >= 1"),
    # a method with no trained weights of its own never takes an outside file's
    **{f"an_outside_policy_for_{model}": ([f"model={model}", "solo.policy=/x/actor.pt"],
                                          f"solo.policy=/x/actor.pt: nothing in this run reads it ({label} has no "
                                          "trained weights of its own")
       for model, label in (("frozen_random", "Frozen random backbone"), ("random", "Random policy"),
                            ("pegmarl", "PegMARL"))},
    # solo-phase settings where no solo phase runs
    "a_selection_beside_a_checkpoint": (["model=mates", "solo.checkpoint=/x/c.pt", "solo.select=best"],
                                        "solo.select=best: nothing in this run reads it (solo.checkpoint=/x/c.pt is "
                                        "the solo policy, so no solo phase trains)"),
    "a_retrain_for_a_method_without_solo_weights": (["model=adapter_only", "solo.retrain=true"],
                                                    "solo.retrain=true: nothing in this run reads it (no solo phase "
                                                    "or solo checkpoint is read: Adapter-only loads no solo weights)"),
    "a_retrain_where_every_model_has_its_checkpoint": (
        ["model=mates", "model.checkpoint=/x/a.pt", "critic_model.checkpoint=/x/c.pt", "solo.retrain=true"],
        "solo.retrain=true: nothing in this run reads it (no solo phase or solo checkpoint is read: every model that "
        "loads solo weights was given its checkpoint)"),
    "a_solo_checkpoint_where_every_model_has_its_own": (
        ["model=mates", "model.checkpoint=/x/a.pt", "critic_model.checkpoint=/x/c.pt", "solo.checkpoint=/x/b.pt"],
        "solo.checkpoint=/x/b.pt: nothing in this run reads it (no solo phase or solo checkpoint is read"),
    "an_expert_selection_beside_its_checkpoint": (
        ["model=r2bc", "expert.checkpoint=/x/e.pt", "expert.select=best"],
        "expert.select=best: nothing in this run reads it (expert.checkpoint=/x/e.pt is the expert policy, so no "
        "expert run trains)"),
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
    the command that makes it, and nothing trained or made in the cache (not even its folder)."""
    cache = tmp_path / "cache"
    with pytest.raises(SystemExit):
        evaluate.main(["--overrides", "algorithm=ippo", "model=solo", "task=vmas/navigation", "experiment=ci",
                       f"solo.cache_dir={cache}", "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "is not in the cache, and the evaluator trains nothing: make it first with `python -m benchmarl.run " in err
    assert not cache.exists(), "a reader made the cache's folders"


def test_a_checkpoint_of_another_seeds_run_is_not_restored_into_that_runs_folder(tmp_path):
    """BenchMARL continues a restored run in its own folder: restoring seed 1's checkpoint
    into a seed-0 run would overwrite seed 1's records with seed 0's (it did, rc 0)."""
    from omegaconf import OmegaConf

    from benchmarl_mates.hydra_callbacks import check_job_task

    other = tmp_path / "seed1"
    (other / ".hydra").mkdir(parents=True)
    composed = compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=1"))
    OmegaConf.save(OmegaConf.masked_copy(composed, [k for k in composed if k != "hydra"]), other / ".hydra" / "config.yaml")
    checkpoint = other / "ippo_navigation_mates__x" / "checkpoints" / "checkpoint_1200.pt"
    checkpoint.parent.mkdir(parents=True)
    checkpoint.write_bytes(b"")  # the check reads the record beside it, not the file
    restore = f"experiment.restore_file={checkpoint}"
    with pytest.raises(ValueError, match=r"is a checkpoint of a run composed with another seed \(its record .*seed1/\.hydra/"
                                         r"config.yaml\): BenchMARL would continue that run in its folder"):
        check_job_task(compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=0", restore)))
    with pytest.raises(ValueError, match=r"another task, model, critic_model"):
        check_job_task(compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=1", "task.n_agents=4",
                                                   "model.lr=1e-3", restore)))
    check_job_task(compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=1", restore)))  # its own: fine
    # more frames is another solo phase than the one the weights came from, unless the solo checkpoint is pinned
    with pytest.raises(ValueError, match=r"another experiment.max_n_frames .* give the checkpoint it recorded, "
                                         r"solo.checkpoint=<its prerequisites.json's path>"):
        check_job_task(compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=1",
                                                   "experiment.max_n_frames=2400", restore)))
    check_job_task(compose_config(ci_overrides(tmp_path, "mates", "vmas/navigation", "seed=1", "experiment.max_n_frames=2400",
                                               f"solo.checkpoint={checkpoint}", restore)))


def test_a_restored_runs_records_are_never_replaced_by_other_inputs(tmp_path):
    """The backstop where the run continues: its prerequisites.json names what its weights came
    from, and a restore that builds on another file is refused, not recorded over it."""
    import json
    from types import SimpleNamespace

    from benchmarl_mates.digests import ChangedInputError
    from benchmarl_mates.prerequisites.step import PrerequisiteStep

    (tmp_path / "prerequisites.json").write_text(json.dumps({"solo": {"path": "/a/solo.pt", "sha256": "a" * 64}}))
    step = PrerequisiteStep.__new__(PrerequisiteStep)
    step.records = {}
    step.experiment = SimpleNamespace(config=SimpleNamespace(restore_file="/a/run/checkpoints/c.pt"), folder_name=tmp_path)
    step.write_record("solo", {"path": "/a/solo.pt", "sha256": "a" * 64})  # the same: fine
    step.records = {}
    with pytest.raises(ChangedInputError, match=r"the run was built on solo /a/solo.pt \(.*prerequisites.json\), this one "
                                                r"would build on /b/solo.pt"):
        step.write_record("solo", {"path": "/b/solo.pt", "sha256": "b" * 64})


def test_a_checkpoint_given_on_the_model_is_recorded_by_its_content(tmp_path):
    """``model.checkpoint=`` was checked, then left out of prerequisites.json: a seed-1 actor
    beside the seed-0 solo critic, and nothing recorded it."""
    from benchmarl_mates.digests import file_sha256
    from benchmarl_mates.prerequisites.record import read_prerequisites

    checkpoint = solo_run(tmp_path, cache=tmp_path / "other").checkpoint()
    experiment = experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"model.checkpoint={checkpoint}"))
    records = read_prerequisites(experiment.folder_name)
    assert records["model.checkpoint"]["sha256"] == file_sha256(checkpoint)
    assert records["model.checkpoint"]["path"] == str(Path(checkpoint).resolve())
    assert "solo" in records  # the critic's, from the solo phase


def test_a_run_record_without_a_digest_is_refused_as_a_cache_record_without_one():
    """One rule for a record that names an input without its sha256 (prerequisites.json's
    entry was taken by its path, run.json's refused): refused, naming the file and the fix."""
    from benchmarl_mates.digests import ChangedInputError
    from benchmarl_mates.prerequisites.record import compare_inputs

    with pytest.raises(ChangedInputError, match=r"^run/prerequisites.json records solo \(/x/solo.pt\) without a sha256 "
                                                r"\(written by an earlier version\), so its content cannot be compared with "
                                                r"what is read now. Train the run again"):
        compare_inputs({"solo": {"path": "/x/solo.pt"}}, {"solo": {"path": "/x/solo.pt", "sha256": "0" * 64}},
                       "run/prerequisites.json", "restore it")


def test_pegmarls_demonstrations_are_known_by_content_recorded_and_leave_the_random_state(tmp_path, capsys):
    """Cached by path, size and mtime, another seed's checkpoint under the old name and time
    reused the old demonstrations; their rollout moved the global RNG, so a first run and its
    rerun from the cache started apart. Now: keyed by the checkpoint's sha256, recorded in
    prerequisites.json, and the two runs start bit-identical."""
    import os

    from benchmarl_mates.digests import file_sha256
    from benchmarl_mates.prerequisites.demonstrations import Demonstrations
    from benchmarl_mates.prerequisites.record import read_prerequisites

    cache = tmp_path / "cache"
    built = []
    for name in ("first", "again"):
        (tmp_path / name).mkdir()
        built.append(experiment_from_overrides(ci_overrides(tmp_path / name, "pegmarl", "vmas/navigation",
                                                            f"solo.cache_dir={cache}", "pegmarl.demonstrations=200")))
    out = capsys.readouterr().out
    assert "demonstrations: 200 transitions -> " in out and "demonstrations reused: " in out
    first, again = ({k: v for k, v in e.losses["agents"].state_dict().items() if isinstance(v, torch.Tensor)}
                     for e in built)
    assert first and first.keys() == again.keys() and all(torch.equal(first[k], again[k]) for k in first)
    record = read_prerequisites(built[0].folder_name)["demonstrations"]
    assert record["sha256"] == file_sha256(record["path"]) and record["transitions"] == 200
    # the key is the checkpoint's content: other bytes under the same name and mtime are another key
    checkpoint = tmp_path / "solo.pt"
    checkpoint.write_bytes(b"seed 0")
    run = solo_run(tmp_path, cache=cache)
    key = Demonstrations(run, str(checkpoint), 200, True).path
    stat = checkpoint.stat()
    checkpoint.write_bytes(b"seed 1")
    os.utime(checkpoint, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert Demonstrations(run, str(checkpoint), 200, True).path != key


def test_a_critic_rate_on_pogemas_shared_encoder_is_refused_not_ignored(tmp_path, capsys):
    """POGEMA's actor and critic share the encoder, trained by one Adam at model.lr: a
    critic_model.lr there was accepted and read by nothing."""
    line = "critic_model.lr=0.001: nothing in this run reads it (on pogema/lifelong actor and critic share"
    assert check.main(["task=pogema/lifelong", "experiment=ci", "model=mates", "critic_model.lr=1e-3"]) == 1
    assert line in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"^" + line.replace("(", r"\(")):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "pogema/lifelong", "critic_model.lr=1e-3"))


def test_the_team_check_of_a_run_returns_the_notes_the_check_prints():
    """Half of Navigation's agent lidar left in o_i: the check named the rays as a note, a
    plugin's run (prerequisites/step.py, check_plugin) dropped it; the run's team check now
    returns it, and the step prints it."""
    from benchmarl.environments import task_config_registry
    from omegaconf import OmegaConf

    from benchmarl_mates.tasks.neighbours import check_mask_in_counterpart, check_team_episodes, counterpart_envs
    from benchmarl_mates.tasks.registry import profile_of

    config = OmegaConf.to_container(compose_config(["algorithm=ippo", "model=mates", "task=vmas/navigation"]).task,
                                    resolve=True)
    task = task_config_registry["vmas/navigation"].get_task(config)
    half = torch.arange(18) >= 12  # rays 6-11 left in o_i
    torch.manual_seed(0)
    alone = check_mask_in_counterpart(task, "agents", (18,), half, "here", True, envs=counterpart_envs(config["n_agents"]))
    notes = check_team_episodes(task, profile_of("vmas/navigation"), "agents", (18,), half, alone, "here", True)
    assert any("are constant in the counterpart's episodes and moved in the team's, as N_i's do" in n for n in notes)


def test_a_solo_checkpoint_from_outside_the_cache_is_read_by_its_own_frames_not_a_missing_record(tmp_path):
    """A fig2 run given a plain BenchMARL checkpoint (no cache entry, so no run.json): the
    lane's copy and the aggregate said its "run record is gone: restore the solo cache entry"."""
    from benchmarl_mates.reproduce.lane import solo_run_record

    cached = Path(solo_run(tmp_path, cache=tmp_path / "other").checkpoint())
    plain = tmp_path / "plain" / "ippo_navigation_mlp__1" / "checkpoints" / cached.name
    plain.parent.mkdir(parents=True)
    shutil.copyfile(cached, plain)
    (tmp_path / "run").mkdir()
    experiment = experiment_from_overrides(ci_overrides(tmp_path / "run", "mates", "vmas/navigation",
                                                        f"solo.checkpoint={plain}"))
    record = solo_run_record(Path(experiment.folder_name))
    assert record == {"frames": torch.load(plain, weights_only=True)["state"]["total_frames"], "checkpoint": str(plain)}


def test_the_job_writes_its_plan_beside_its_hydra_record_and_readers_read_it(tmp_path):
    """plan.json: what the run reads, written once by the job's check (benchmarl.run's and a
    reproduce job's) in the job's output folder; the aggregate reads it there."""
    from omegaconf import open_dict

    from benchmarl_mates.hydra_callbacks import TaskConfigCheck
    from benchmarl_mates.plan import PLAN_FILE, read_plan

    config = compose_config(["scale=mini", "algorithm=isac", "task=vmas/discovery_lidar", "model=layers/mlp",
                             "solo.select=best_headline"], "reproduce")
    with open_dict(config):
        config.hydra.runtime.output_dir = str(tmp_path)
    TaskConfigCheck().on_job_start(config)
    recorded = read_plan(tmp_path)
    assert recorded.label == "Classic MARL" and not recorded.reads("solo.select") and recorded.reads("task")
    (tmp_path / PLAN_FILE).write_text('{"label": "MATES"')
    with pytest.raises(ValueError, match=r"plan.json cannot be read \(JSONDecodeError: .*\): it was cut or changed by "
                                         r"hand; restore it, or delete it"):
        read_plan(tmp_path)


def test_a_run_folder_without_room_is_refused_before_the_run_trains(tmp_path, monkeypatch):
    """The cache's room was checked before a solo phase trained, the run folder's was not:
    a full disk lost the trained run at its final save."""
    import collections
    import shutil as shutil_module

    from benchmarl_mates.prerequisites import room

    real = shutil_module.disk_usage
    usage = collections.namedtuple("usage", "total used free")
    monkeypatch.setattr(room.shutil, "disk_usage",
                        lambda path: usage(1, 1, 1 << 10) if str(path).startswith(str(tmp_path)) else real(path))
    with pytest.raises(OSError, match=r"^The run folder .* has 0 MiB free, but the run's checkpoint needs about [0-9.,]+ MiB: "
                                      r"free space there, or set experiment.save_folder"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation"))


def test_a_solo_record_whose_frames_were_edited_is_refused_not_plotted(tmp_path):
    """Fig. 2 places a run after its solo phase's frames, read from the cache entry's run.json:
    edited by hand, they shifted the x axis without a word. The run records them when built."""
    import json

    from benchmarl_mates.digests import ChangedInputError
    from benchmarl_mates.reproduce.lane import solo_run_record

    cache = tmp_path / "cache"
    (tmp_path / "run").mkdir()
    experiment = experiment_from_overrides(ci_overrides(tmp_path / "run", "mates", "vmas/navigation",
                                                        f"solo.cache_dir={cache}"))
    folder = Path(experiment.folder_name)
    frames = solo_run_record(folder)["frames"]
    (record,) = cache.rglob("run.json")
    edited = json.loads(record.read_text())
    edited["frames"] = frames * 10
    record.write_text(json.dumps(edited))
    with pytest.raises(ChangedInputError, match=rf"says its solo run trained {frames * 10} frames, but .*prerequisites.json "
                                                rf"recorded {frames} when this run was built on it"):
        solo_run_record(folder)


def test_a_settings_node_the_method_lacks_is_named_before_hydras_own_error():
    """``model=r2bc solo.policy=...`` ended in OmegaConf's "Missing mandatory value: solo"."""
    from benchmarl_mates.methods import settings_node_hints

    assert settings_node_hints(["model=r2bc", "solo.policy=/x/a.pt", "expert.select=best"]) == [
        "[benchmarl-mates] solo.policy=/x/a.pt: R2BC reads no solo.* setting (it reads expert.*, r2bc.*; Hydra's error "
        "follows): drop it."]
    assert settings_node_hints(["model=layers/mlp", "solo.select=best"])[0].startswith(
        "[benchmarl-mates] solo.select=best: Classic MARL reads no solo.* setting (it reads no settings node")
    assert settings_node_hints(["model=mates", "solo.select=best", "+expert.select=best"]) == []  # the plan's to refuse
    assert len(settings_node_hints(["model=r2bc", "+solo.policy=/x/a.pt"])) == 1  # Hydra fails on the unset solo


@pytest.mark.parametrize("path", ["/tmp/é/solo.pt", "/tmp/a b/solo.pt", "/tmp/it's/solo.pt", "/tmp/a\\b/solo.pt",
                                  "/tmp/${x}/solo.pt", "/tmp/ends\\"])
def test_a_recorded_path_goes_back_to_hydra_as_it_was(path):
    """The evaluator passed recorded paths back unquoted: one with non-ASCII letters trained,
    then every team-size evaluation failed in Hydra's override parser."""
    from benchmarl_mates.override_hints import path_override

    config = compose_config(["algorithm=ippo", "model=mates", "task=vmas/navigation", path_override("solo.checkpoint", path)])
    assert config.solo.checkpoint == path


def test_two_runs_that_read_the_same_are_refused_not_pooled(tmp_path):
    """A sweep that gives the Random policy a solo budget it does not read makes a second
    Random policy run of seed 0: the figures pooled both, counting its episodes twice."""
    runs = _copy_runs(tmp_path, "algorithm=isac,model=random,seed=0,*/*")
    (original,) = [p.parent.parent for p in runs.rglob(".hydra/overrides.yaml")]
    twin = original.parent / (original.name + "_with_budget")
    shutil.copytree(original, twin)
    given = twin / ".hydra" / "overrides.yaml"
    given.write_text(given.read_text() + "- solo.experiment.max_n_frames=2400\n")
    with pytest.raises(ValueError, match=r"2 runs of Random policy, seed 0, in ISAC vmas/discovery_lidar, 600,000 frames "
                                         r"read the same settings and differ only in settings none of them reads"):
        finished_runs(runs, "fig4")


def test_the_evaluator_refuses_to_evaluate_an_untrained_method_from_its_overrides(tmp_path, capsys):
    """``--overrides model=mates`` evaluated an untrained adapter as MATES (rc 0; Adapter-only,
    which needs no solo phase, here); a bad option there ended in a traceback."""
    with pytest.raises(SystemExit):
        evaluate.main(["--overrides", "algorithm=ippo", "model=adapter_only", "task=vmas/navigation", "experiment=ci",
                       "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "this method trains (" in err and "so built from its overrides it is untrained" in err
    assert not (tmp_path / "team_sizes.json").exists()
    with pytest.raises(SystemExit):
        evaluate.main(["--overrides", "algorithm=ippo", "model=random", "task=vmas/navigation", "experiment=ci",
                       "solo.select=bestt", "--n-agents", "2", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert "solo.select must be one of" in err.strip().splitlines()[-1] and "Traceback" not in err


def test_a_run_saved_outside_its_hydra_folder_can_be_evaluated(tmp_path, capsys):
    """``experiment.save_folder=<elsewhere>``: the evaluator found no .hydra above the run and
    said it was not started through Hydra. The run's folder now holds a copy of it and of its
    plan, whose digest the run recorded: an edited or deleted plan is refused."""
    import hashlib
    import json
    import subprocess
    import sys

    from benchmarl_mates import inspection
    from benchmarl_mates.evaluate import latest_checkpoint, run_overrides

    (tmp_path / "out").mkdir()
    subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
                    "experiment=ci", f"experiment.save_folder={tmp_path / 'out'}", f"hydra.run.dir={tmp_path / 'job'}"],
                   cwd=tmp_path, check=True, capture_output=True, timeout=900)
    (folder,) = (tmp_path / "out").iterdir()
    assert (folder / ".hydra" / "overrides.yaml").is_file() and (folder / "plan.json").is_file()
    overrides, config_name = run_overrides(latest_checkpoint(folder).parent.parent)
    assert config_name == "config" and "model=mates" in overrides
    # the run records its job's plan by digest; the copy beside it is the same file
    (experiment,) = [p.parent for p in folder.rglob("prerequisites.json")]
    record = json.loads((experiment / "prerequisites.json").read_text())["plan"]
    assert record["path"] == str((tmp_path / "job" / "plan.json").resolve())
    assert record["sha256"] == hashlib.sha256((folder / "plan.json").read_bytes()).hexdigest()
    # a plan edited so that it still reads (the same method, an option's verdict flipped) is no longer the run's
    plan = json.loads((folder / "plan.json").read_text())
    plan["options"]["model"]["unread"] = "edited"
    (folder / "plan.json").write_text(json.dumps(plan))
    with pytest.raises(ValueError, match=r"plan.json is not the plan its run wrote \(sha256 [0-9a-f]{12}\.\.\. in .*"
                                         r"prerequisites.json\): it was changed since; restore it"):
        run_overrides(latest_checkpoint(folder).parent.parent)
    capsys.readouterr()
    with pytest.raises(SystemExit):  # the inspection refuses it in one line too (it ended in a traceback)
        inspection.main([str(latest_checkpoint(folder).parent.parent), "--episodes", "1"])
    err = capsys.readouterr().err
    assert "plan.json is not the plan its run wrote" in err.strip().splitlines()[-1] and "Traceback" not in err
    (folder / "plan.json").unlink()
    with pytest.raises(ValueError, match=r"plan.json is gone, but the run recorded it"):
        run_overrides(latest_checkpoint(folder).parent.parent)


def test_a_plan_that_names_another_method_than_its_run_is_refused(tmp_path):
    """plan.json's label edited to Classic MARL made the aggregate show a MATES run as one."""
    import json

    runs = _copy_runs(tmp_path, f"algorithm=isac,model=mates,seed=0,solo.experiment.max_n_frames=1920000,{SOLO_BUDGET}/*")
    (folder,) = [p.parent.parent for p in runs.rglob(".hydra/overrides.yaml")]
    (folder / "plan.json").write_text(json.dumps({"label": "Classic MARL", "options": {}}))
    with pytest.raises(ValueError, match=r"plan.json names the method 'Classic MARL', but the run's .hydra record "
                                         r"composed model=mates \(MATES\)"):
        finished_runs(runs, "fig3")


#: methods whose runs the every-door test trains (the default suite: one that trains an
#: adapter, one with nothing to train, and each expert-guided baseline's own inputs)
DOOR_METHODS = [pytest.param(m, marks=() if m in ("mates", "random", "pegmarl", "r2bc") else (pytest.mark.slow,))
                for m in ("mates", "mates_nh", "finetune", "solo", "solo_visible", "random", "adapter_only",
                          "frozen_random", "pegmarl", "r2bc", "layers/mlp")]


@pytest.mark.parametrize("method", DOOR_METHODS)
def test_the_evaluator_and_the_inspection_train_nothing_through_any_door(method, tmp_path, monkeypatch, capsys):
    """A finished run of every method, read by the evaluator through each of its doors (the
    run folder, a checkpoint, and ``--overrides`` where the method has nothing to train) and
    by the inspection, with every way to train made to raise: each reads, none trains."""
    import subprocess
    import sys

    from benchmarl.experiment import Experiment

    from benchmarl_mates import inspection

    run = tmp_path / "run"
    overrides = ["algorithm=ippo", f"model={method}", "task=vmas/navigation", "experiment=ci"]
    done = subprocess.run([sys.executable, "-m", "benchmarl.run", *overrides, f"hydra.run.dir={run}"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    (checkpoint,) = run.glob("*/checkpoints/checkpoint_1200.pt")

    def trains(*args, **kwargs):
        raise AssertionError("a reader trained")

    for owner, name in ((Experiment, "run"), (Experiment, "_optimizer_loop"), (torch.optim.Adam, "step")):
        monkeypatch.setattr(owner, name, trains)
    evaluate.main([str(run), "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path / "by_folder")])
    evaluate.main([str(checkpoint), "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path / "by_checkpoint")])
    for door in ("by_folder", "by_checkpoint"):
        assert (tmp_path / door / "team_sizes.json").is_file()
    capsys.readouterr()
    door = ["--overrides", *overrides, "--n-agents", "2", "--episodes", "1", "--out", str(tmp_path / "by_overrides")]
    if method in ("solo", "solo_visible", "random"):  # nothing to train: its overrides are the method
        evaluate.main(door)
        assert (tmp_path / "by_overrides" / "team_sizes.json").is_file()
    else:  # refused in one line: untrained, or (R2BC) its expert for this team size is not cached
        with pytest.raises(SystemExit):
            evaluate.main(door)
        err = capsys.readouterr().err
        assert ("built from its overrides it is untrained" in err if method != "r2bc" else
                "The expert run " in err and "task.n_agents=2` (its expert run is then cached), or give its checkpoint "
                "(expert.checkpoint=...)" in err), err[-400:]
    if method in ("mates", "mates_nh", "adapter_only", "frozen_random"):  # an adapter to picture
        inspection.main([str(checkpoint.parent.parent), "--episodes", "2", "--out", str(tmp_path / "inspection")])
        assert (tmp_path / "inspection" / "inspection.csv").is_file()


def test_every_job_of_one_run_writes_the_same_plan(tmp_path):
    """fig3's and fig4's sweeps share their runs: the second job rewrote plan.json with its
    own reproduce.* options, and the run's recorded digest then refused its evaluation. The
    job's own options are no part of what the run reads."""
    from omegaconf import open_dict

    from benchmarl_mates.hydra_callbacks import TaskConfigCheck
    from benchmarl_mates.plan import PLAN_FILE

    written = []
    for figure in ("fig3", "fig4"):
        config = compose_config(["scale=ci", "algorithm=ippo", "task=vmas/navigation", "model=mates", "task.n_agents=8",
                                 f"reproduce.figure={figure}", f"reproduce.out={tmp_path / figure}"], "reproduce")
        with open_dict(config):
            config.hydra.runtime.output_dir = str(tmp_path)
        TaskConfigCheck().on_job_start(config)
        written.append((tmp_path / PLAN_FILE).read_bytes())
    assert written[0] == written[1]
    assert b'"model"' in written[0] and b"reproduce." not in written[0]
