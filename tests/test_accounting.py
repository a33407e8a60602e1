"""Table I from the networks really built (IPPO)."""
import pytest

from benchmarl_mates.accounting import count_parameters, experiment_parameter_counts

TABLE_I = {
    ("vmas/navigation", "mates"): 5_029,
    ("vmas/navigation", "mates_nh"): 4_772,
    ("vmas/discovery_lidar", "mates"): 8_383,
    ("vmas/discovery_lidar", "mates_nh"): 8_126,
}


@pytest.mark.parametrize("task,model", list(TABLE_I))
def test_table_i_mates_counts(build, task, model):
    experiment = build(model, task)
    counts = experiment_parameter_counts(experiment)["agents"]
    assert counts.trainable == TABLE_I[task, model]
    assert counts.parts["adapter"] == TABLE_I[task, "mates_nh"]
    assert counts.parts.get("value_head", 0) == TABLE_I[task, model] - TABLE_I[task, "mates_nh"]


@pytest.mark.parametrize(
    "task,ours,paper", [("vmas/navigation", 142_597, 142_602), ("vmas/discovery_lidar", 149_253, 149_258)]
)
def test_classic_marl_counts_and_the_paper_difference(build, task, ours, paper):
    experiment = build("layers/mlp", task)
    loss = experiment.losses["agents"]
    assert experiment_parameter_counts(experiment)["agents"].trainable == ours
    assert count_parameters(loss).total == ours
    # The paper's Classic row also counts ClipPPOLoss' five scalar buffers
    # (entropy_coeff, critic_coeff, clip_epsilon, gamma, lmbda).
    assert ours + sum(b.numel() for b in loss.buffers()) == paper
