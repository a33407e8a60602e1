"""A reproduce job killed mid-training resumes from its newest checkpoint when rerun."""
import json
import os
import signal
import subprocess
import sys
import time

import torch

from benchmarl_mates.reproduce.resume import checkpoint_interval, resume_point

from conftest import solo_tensors

JOB = [sys.executable, "-m", "benchmarl_mates.reproduce.job", "scale=ci", "algorithm=ippo", "task=vmas/navigation",
       "model=mates", "seed=0", "experiment.max_n_frames=2400"]


def _marl_eval_steps(experiment):
    (log,) = [p for p in experiment.glob("*.json") if p.name != "prerequisites.json"]
    (run,) = [seeds for env in json.loads(log.read_text()).values() for task in env.values()
              for algorithm in task.values() for seeds in algorithm.values()]
    return sorted(v["step_count"] for k, v in run.items() if k.startswith("step_"))


def test_a_killed_job_resumes_from_its_newest_checkpoint_and_ends_with_one_result(tmp_path):
    out = tmp_path / "out"
    command = [*JOB, f"reproduce.out={out}"]
    run = out / "runs" / "ci" / "algorithm=ippo,experiment.max_n_frames=2400,model=mates,seed=0,task=vmas/navigation"
    first = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    deadline = time.time() + 600
    # killed once checkpoint_1200 stands alone: the job writes the newest before it removes the one before
    # (a kill between the two leaves both, and the resume takes the newest; here the count is asserted)
    while ([p.name for p in run.glob("*/checkpoints/checkpoint_*.pt")] != ["checkpoint_1200.pt"]
           and first.poll() is None and time.time() < deadline):
        time.sleep(0.05)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    (left,) = run.glob("*/checkpoints/checkpoint_*.pt")  # only the newest is kept
    killed_at = int(left.stem.split("_")[-1])
    assert 1200 <= killed_at < 2400, "the job was not killed mid-training"
    assert json.loads((run / "status.json").read_text())["state"] == "running train"

    again = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"resuming from {left} ({killed_at:,} frames)" in again.stdout
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "done" and status["frames"] == 2400
    assert [r["checkpoint"] for r in status["resumed_from"]] == [str(left)]
    (experiment,) = [p.parent for p in run.glob("*/config.pkl")]  # one experiment, resumed in place
    (final,) = experiment.glob("checkpoints/checkpoint_*.pt")
    assert final.name == "checkpoint_2400.pt"
    # one result: every evaluation once, each iteration's scalars once
    assert _marl_eval_steps(experiment) == [600, 1200, 1800, 2400]
    (iterations,) = experiment.glob("*/scalars/counters_iter.csv")
    assert [line.split(",")[0] for line in iterations.read_text().split()] == [str(i) for i in range(4)]

    state = torch.load(final, map_location="cpu", weights_only=True)
    solo = json.loads((experiment / "prerequisites.json").read_text())["solo"]["path"]
    frozen = 0
    for network in ("actor", "critic"):
        prefix = f"{network}_network_params."
        trained = {k[len(prefix):]: v for k, v in state["loss_agents"].items() if k.startswith(prefix)}
        for name, tensor in trained.items():
            if "backbone.model." not in name or (network == "critic" and "mlp.params.4." in name):
                continue  # the adapters, and the critic's value head that MATES trains
            (solo_value,) = [v for k, v in solo_tensors(solo, network).items()
                             if k.endswith(name.split("backbone.model.", 1)[1])]
            assert torch.equal(tensor, solo_value), f"{network} {name} moved"
            frozen += 1
    assert frozen == 10  # 3 Linear layers x (weight, bias) per network, less the value head
    # the optimizers' state travels with the checkpoint (BenchMARL's own holds none)
    adam = state["mates_optimizers"]["agents"]["loss_objective"]["state"]
    assert adam and all(int(s["step"]) > 0 for s in adam.values())


def test_resume_point_clears_what_a_kill_left_and_refuses_two_experiments(tmp_path):
    assert resume_point(tmp_path) is None
    started = tmp_path / "exp_a"
    (started / "checkpoints").mkdir(parents=True)
    (started / "config.pkl").write_bytes(b"")
    (started / "checkpoints" / "checkpoint_600.pt.tmp123").write_bytes(b"half")
    assert resume_point(tmp_path) is None and not started.exists()  # killed before its first checkpoint

    for name, frames in (("exp_b", 600), ("exp_b", 1200)):
        (tmp_path / name / "checkpoints").mkdir(parents=True, exist_ok=True)
        (tmp_path / name / "config.pkl").write_bytes(b"")
        (tmp_path / name / "checkpoints" / f"checkpoint_{frames}.pt").write_bytes(b"")
    assert resume_point(tmp_path) == tmp_path / "exp_b" / "checkpoints" / "checkpoint_1200.pt"
    (tmp_path / "exp_c" / "checkpoints").mkdir(parents=True)
    (tmp_path / "exp_c" / "config.pkl").write_bytes(b"")
    (tmp_path / "exp_c" / "checkpoints" / "checkpoint_600.pt").write_bytes(b"")
    try:
        resume_point(tmp_path)
    except RuntimeError as error:
        assert "several experiments" in str(error) and "exp_b" in str(error) and "exp_c" in str(error)
    else:
        raise AssertionError("two experiments with checkpoints were not refused")


def test_checkpoint_interval_is_whole_batches():
    assert checkpoint_interval(60_000, 6_000) == 60_000
    assert checkpoint_interval(1_000, 600) == 1_200
    assert checkpoint_interval(0, 600) == 0
