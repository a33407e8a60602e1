"""Evaluation videos (``experiment.render=true``): where a logger's video path works in this
environment it writes a playable video of an evaluation episode; where it cannot, the run is
refused before training with the way to videos here (``benchmarl_mates/videos.py``)."""
import re
import subprocess
import sys

import pytest

from benchmarl_mates import videos
from benchmarl_mates.compose import experiment_from_overrides

from conftest import ci_overrides


def _frames(path):
    """``(width, height), [frame bytes]`` of a video file, decoded by ffmpeg (imageio-ffmpeg's)."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    return tuple(meta["size"]), list(reader)


def test_a_rendered_mates_run_writes_a_playable_video_of_each_evaluation(tmp_path):
    """README's command with rendering on, logged offline by wandb: one mp4 per evaluation in
    the run folder, each an episode whose frames change (agents move)."""
    run = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "benchmarl.run", "algorithm=ippo", "model=mates", "task=vmas/navigation",
                           "experiment=ci", "experiment.render=true", "experiment.loggers=[wandb]",
                           "+experiment.wandb_extra_kwargs.offline=true", f"hydra.run.dir={run}"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900, env={**__import__("os").environ,
                                                                                          "WANDB_SILENT": "true"})
    assert done.returncode == 0, done.stderr[-3000:]
    found = sorted(run.glob("*/wandb/offline-run-*/files/media/videos/eval/video_*.mp4"))
    assert len(found) == 2, found  # experiment=ci evaluates at 600 and 1,200 frames
    for video in found:
        size, frames = _frames(video)
        assert size == (700, 700) and len(frames) > 10
        assert len(set(frames)) > 1, f"{video}: every frame is the same"


def test_the_csv_logger_without_write_video_is_refused_with_the_way_to_videos_here(tmp_path):
    import torchvision.io

    if hasattr(torchvision.io, "write_video"):
        pytest.skip("this torchvision writes the CSV logger's videos")
    with pytest.raises(ValueError, match=r"experiment.render=true with experiment.loggers=\['csv'\]: the csv logger writes "
                                         r"its video through torchvision.io.write_video, which torchvision .* no longer "
                                         r"has .*\[video\]' and log them offline with wandb: experiment.loggers=\[wandb\] "
                                         r"\+experiment.wandb_extra_kwargs.offline=true"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "experiment.render=true",
                                               "experiment.loggers=[csv]"))


@pytest.mark.parametrize("logger,missing,message", [
    ("wandb", "moviepy.editor", r"wandb encodes the video with moviepy 1 \(moviepy.editor\) and imageio, and "
                                r"moviepy.editor is not installed .*pip install -c constraints.txt 'benchmarl-mates\[video\]'"),
    ("wandb", "imageio", r"and imageio is not installed"),
    ("tensorboard", "moviepy.editor", r"torch's TensorBoard writer encodes the video with moviepy 1 .*drops the video"),
])
def test_a_logger_whose_video_library_is_missing_is_refused_before_training(tmp_path, monkeypatch, logger, missing,
                                                                            message):
    """Without its video library wandb stops the run at its first evaluation, and torch's
    TensorBoard writer drops the video with one printed line: both refused before training."""
    installed = videos._installed
    monkeypatch.setattr(videos, "_installed", lambda module: module != missing and installed(module))
    if logger == "tensorboard" and not installed("tensorboard"):
        monkeypatch.setattr(videos, "_installed", lambda module: module != missing)
    assert videos.video_problem(logger) is not None
    with pytest.raises(ValueError, match=message):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "experiment.render=true",
                                               f"experiment.loggers=[{logger}]",
                                               *(["+experiment.wandb_extra_kwargs.offline=true"] if logger == "wandb"
                                                 else [])))


def test_wandb_online_without_a_login_is_refused_naming_the_offline_setting(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    monkeypatch.delenv("WANDB_MODE", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))  # no ~/.netrc
    overrides = ci_overrides(tmp_path, "mates", "vmas/navigation", "experiment.loggers=[wandb]")
    with pytest.raises(ValueError, match=r"experiment.loggers=\['wandb'\]: wandb logs online and finds no login here "
                                         r".*\+experiment.wandb_extra_kwargs.offline=true, or WANDB_MODE=offline"):
        experiment_from_overrides(overrides)
    monkeypatch.setenv("WANDB_MODE", "offline")
    assert videos.wandb_login_problem(offline=False) is None


@pytest.mark.slow
def test_the_csv_loggers_videos_come_back_on_the_releases_readme_names():
    """README's way back to the csv logger's videos: a fresh venv with torch 2.10.0 and
    torchvision 0.25.0 (``.ci/csv_videos``: minutes, about 7.5 GB)."""
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / ".ci" / "csv_videos"
    done = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=3600)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "csv logger: " in done.stdout and " video(s) written" in done.stdout


def test_rendering_a_task_without_a_render_is_refused_not_trained_without_a_video(tmp_path, capsys):
    """POGEMA's task has no render: BenchMARL skipped rendering without a word, the run
    trained and wrote no video (rc 0). Refused by the run and the check alike."""
    from benchmarl_mates import check

    overrides = ["experiment.render=true", "experiment.loggers=[wandb]", "+experiment.wandb_extra_kwargs.offline=true"]
    line = ("experiment.render=true: pogema/lifelong has no render (its Task.has_render is False), so no video is "
            "written: set experiment.render=false.")
    with pytest.raises(ValueError) as refused:
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "pogema/lifelong", *overrides))
    assert str(refused.value) == line
    assert check.main(["task=pogema/lifelong", "experiment=ci", *overrides]) == 1
    assert capsys.readouterr().err.strip().splitlines()[-1] == f"[check] problem: {line}"


def test_a_logger_whose_library_is_missing_is_refused_by_the_check_and_the_run(tmp_path, monkeypatch, capsys):
    """TensorBoard without its library: the check passed and the run stopped after its set-up
    with a traceback (``torch.utils.tensorboard could not be imported``)."""
    from benchmarl_mates import check

    installed = videos._installed
    monkeypatch.setattr(videos, "_installed", lambda module: module != "tensorboard" and installed(module))
    line = (r"experiment.loggers=\['tensorboard'\]: tensorboard is not installed, so BenchMARL's logger stops the run: "
            r"pip install tensorboard, or drop it")
    with pytest.raises(ValueError, match=line):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "experiment.loggers=[tensorboard]"))
    assert check.main(["task=vmas/navigation", "experiment=ci", "experiment.loggers=[tensorboard]"]) == 1
    assert re.search(line, capsys.readouterr().err.strip().splitlines()[-1])
