"""Bad input stops before any training, with an error that names the fix."""
import pytest

from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.checkpoints import CheckpointError
from conftest import ci_overrides, solo_run


def test_solo_checkpoint_of_another_observation_size(tmp_path):
    # A solo policy trained with 8 lidar rays (14 features) cannot drive 18-feature agents.
    checkpoint = solo_run(tmp_path, cache=tmp_path / "other", n_lidar_rays=8).checkpoint()
    with pytest.raises(CheckpointError, match=r"\(256, 18\).*\(256, 14\).*retrain"):
        experiment_from_overrides(ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={checkpoint}"))


def test_missing_solo_checkpoint(tmp_path):
    with pytest.raises(CheckpointError, match="not found.*solo.checkpoint"):
        experiment_from_overrides(
            ci_overrides(tmp_path, "mates", "vmas/navigation", f"solo.checkpoint={tmp_path}/none.pt")
        )


def test_not_a_benchmarl_checkpoint(tmp_path):
    import torch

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
