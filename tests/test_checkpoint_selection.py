"""solo.select / expert.select: a prerequisite run keeps its last checkpoint, or the one of
its best evaluation (by mean episode return, or by the task's headline metric)."""
import json
from pathlib import Path
from types import SimpleNamespace

import pytest
import torch
from tensordict import TensorDict

from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.prerequisites.selection import BestEvaluationCheckpoint, evaluation_return, Headline
from conftest import ci_overrides, solo_run


def rollout(rewards, done_at=None):
    """A ``(steps,)`` rollout of 2 agents with per-step ``rewards`` (agents: r and 3r) and
    a global done at step ``done_at``."""
    steps = len(rewards)
    reward = torch.tensor(rewards, dtype=torch.float32)[:, None, None] * torch.tensor([1.0, 3.0])[None, :, None]
    done = torch.zeros(steps, 1, dtype=torch.bool)
    if done_at is not None:
        done[done_at] = True
    return TensorDict({"next": {"agents": {"reward": reward}, "done": done}}, batch_size=[steps])


def test_evaluation_return_sums_to_the_first_done_and_averages_agents_and_episodes():
    first = rollout([1.0, 1.0, 5.0, 100.0], done_at=2)  # 7 per step-unit, the 100 is after the done
    second = rollout([0.5, 0.5, 0.5, 0.5])  # no done: the whole rollout
    # agents' returns are R and 3R, their mean 2R: episodes 14 and 4
    assert evaluation_return([first, second], ["agents"]) == pytest.approx(9.0)


class FakeExperiment(SimpleNamespace):
    """What the callback reads of a BenchMARL experiment; its state is its frame count."""

    def state_dict(self):
        return {"frames": torch.tensor(self.total_frames)}


def test_the_best_evaluation_is_kept_and_the_others_removed(tmp_path):
    experiment = FakeExperiment(folder_name=tmp_path, total_frames=0, group_map={"agents": ["agent_0"]})
    keeper = BestEvaluationCheckpoint()
    keeper.experiment = experiment
    for frames, reward in ((600, 1.0), (1200, 3.0), (1800, 2.0), (2400, 3.0)):
        experiment.total_frames = frames
        keeper.on_evaluation_end([rollout([reward])])
    kept = sorted((tmp_path / "checkpoints").iterdir())
    assert [p.name for p in kept] == ["checkpoint_1200.pt"]  # 3.0 first at 1200; the tie at 2400 keeps it
    assert torch.load(kept[0], weights_only=True)["frames"] == 1200
    assert keeper.selected == {"frames": 1200, "evaluation_return": pytest.approx(6.0)}


def _steps(episode, config):
    """A fake headline: the episode's length."""
    return {"steps": torch.tensor(float(episode.batch_size[0]))}


@pytest.mark.parametrize("lower_is_better, kept", [(True, 1200), (False, 1800)])
def test_best_headline_keeps_the_evaluation_of_best_headline_not_of_best_return(tmp_path, lower_is_better, kept):
    experiment = FakeExperiment(folder_name=tmp_path, total_frames=0, group_map={"agents": ["agent_0"]},
                                task=SimpleNamespace(config={}))
    keeper = BestEvaluationCheckpoint(Headline("steps", _steps, lower_is_better))
    keeper.experiment = experiment
    # (frames, per-step reward, episode length): the best return (1800: 5 x 4) is the longest episode
    for frames, reward, length in ((600, 1.0, 3), (1200, 0.5, 2), (1800, 5.0, 4), (2400, 0.1, 2)):
        experiment.total_frames = frames
        keeper.on_evaluation_end([rollout([reward] * length, done_at=length - 1)])
    assert [p.name for p in (tmp_path / "checkpoints").iterdir()] == [f"checkpoint_{kept}.pt"]
    assert keeper.selected["frames"] == kept and keeper.selected["headline"] == "steps"
    assert keeper.selected["headline_value"] == {1200: 2.0, 1800: 4.0}[kept]
    assert keeper.selected["evaluation_return"] == pytest.approx({1200: 2.0, 1800: 40.0}[kept])


def test_solo_phase_keeps_its_best_evaluation(tmp_path):
    best = solo_run(tmp_path, cache=tmp_path / "cache", select="best")
    last = solo_run(tmp_path)  # the session's cached solo phase
    assert best.key() != last.key()  # another run: its weights are chosen otherwise
    checkpoint = best.checkpoint()
    assert sorted(checkpoint.parent.glob("*.pt*")) == [checkpoint]
    record = json.loads((best.folder / "run.json").read_text())
    assert record["selected"]["frames"] in (600, 1200)  # experiment=ci evaluates at both
    assert Path(checkpoint).name == f"checkpoint_{record['selected']['frames']}.pt"
    last.checkpoint()
    assert "selected" not in json.loads((last.folder / "run.json").read_text())
    experiment = experiment_from_overrides(
        ci_overrides(tmp_path, "mates", "vmas/navigation", "solo.select=best", f"solo.cache_dir={tmp_path / 'cache'}")
    )
    assert experiment.model_config.checkpoint == str(checkpoint)  # the MATES run loads the kept one


def test_a_solo_phase_by_headline_keeps_the_evaluation_of_fewest_steps_to_complete(tmp_path):
    by_return = solo_run(tmp_path, cache=tmp_path / "cache", select="best")
    by_headline = solo_run(tmp_path, cache=tmp_path / "cache", select="best_headline")
    assert by_headline.key() != by_return.key()
    checkpoint = by_headline.checkpoint()
    selected = json.loads((by_headline.folder / "run.json").read_text())["selected"]
    assert selected["headline"] == "steps_to_complete" and Path(checkpoint).name == f"checkpoint_{selected['frames']}.pt"
    # the solo run's own evaluations (BenchMARL's csv logger: iteration, value), one per 600 frames
    (scalars,) = by_headline.folder.glob("*/*/scalars")
    steps = [float(line.split(",")[1]) for line in (scalars / "eval_agents_steps_to_complete.csv").read_text().split()]
    fewest = min(range(len(steps)), key=steps.__getitem__)  # the earlier of a tie
    assert selected["frames"] == 600 * (fewest + 1) and selected["headline_value"] == pytest.approx(steps[fewest])


def test_an_unknown_selection_names_the_choices(tmp_path):
    with pytest.raises(ValueError, match=r"solo.select must be one of \('last', 'best', 'best_headline'\), got 'top'"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", "solo.select=top"))


def test_best_without_evaluations_names_the_fix(tmp_path):
    with pytest.raises(ValueError, match=r"solo.select=best .* set experiment.evaluation=true"):
        experiment_from_overrides(
            ci_overrides(tmp_path, "mates", "vmas/navigation", "solo.select=best", "experiment.evaluation=false")
        )
