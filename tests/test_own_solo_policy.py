"""A user's own solo policy: a one-agent checkpoint made by plain BenchMARL, in a process
that never imports this package, works as ``solo.checkpoint=`` under every algorithm it
can serve (the independent algorithm of each family, and the algorithm itself with one
agent); one of another task is refused on its shapes before anything trains."""
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from benchmarl_mates.checkpoints import CheckpointError
from benchmarl_mates.compose import experiment_from_overrides

#: made with BenchMARL's Python API alone; fails if anything of this package was imported
PLAIN_BENCHMARL = """
import sys
from pathlib import Path
from benchmarl.algorithms import algorithm_config_registry
from benchmarl.environments import task_config_registry
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.models import MlpConfig

algorithm, task, folder, discrete = sys.argv[1:5]
built = task_config_registry[task].get_from_yaml()
built.config["n_agents"] = 1
config = ExperimentConfig.get_from_yaml()
for name, value in dict(max_n_frames=1200, on_policy_collected_frames_per_batch=600, on_policy_n_envs_per_worker=6,
                        on_policy_minibatch_size=200, on_policy_n_minibatch_iters=2,
                        off_policy_collected_frames_per_batch=600, off_policy_n_envs_per_worker=6,
                        off_policy_n_optimizer_steps=4, off_policy_train_batch_size=64, off_policy_memory_size=10_000,
                        loggers=[], render=False, evaluation=False, checkpoint_at_end=True, save_folder=folder,
                        prefer_continuous_actions=discrete != "discrete").items():
    setattr(config, name, value)
Experiment(task=built, algorithm_config=algorithm_config_registry[algorithm].get_from_yaml(),
           model_config=MlpConfig.get_from_yaml(), critic_model_config=MlpConfig.get_from_yaml(),
           seed=0, config=config).run()
ours = [m for m in sys.modules if m.split(".")[0] == "benchmarl_mates" or m.startswith("hydra_plugins.benchmarl_mates")]
assert not ours, ours
print(next(Path(folder).rglob("checkpoint_*.pt")))
"""

DISCRETE = {"iql", "vdn", "qmix"}


def plain_benchmarl_checkpoint(folder: Path, algorithm: str, task: str = "vmas/navigation") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    done = subprocess.run([sys.executable, "-c", PLAIN_BENCHMARL, algorithm, task, str(folder),
                           "discrete" if algorithm in DISCRETE else "continuous"],
                          capture_output=True, text=True, timeout=600, cwd=folder)
    assert done.returncode == 0, done.stderr[-3000:]
    return Path(done.stdout.strip().splitlines()[-1])


def _mates(tmp_path, algorithm, checkpoint, task="vmas/navigation"):
    discrete = ["experiment.prefer_continuous_actions=false"] if algorithm in DISCRETE else []
    return experiment_from_overrides([f"algorithm={algorithm}", "model=mates", f"task={task}", "experiment=ci",
                                      f"experiment.save_folder={tmp_path}", f"solo.checkpoint={checkpoint}", *discrete])


#: (the algorithm of the user's one-agent run, the MATES run's algorithm)
CELLS = [("ippo", "mappo"), ("iql", "qmix"), ("ippo", "ippo"), ("isac", "isac"), ("isac", "masac"), ("iddpg", "iddpg"),
         ("iddpg", "maddpg"), ("iql", "iql"), ("iql", "vdn"), ("mappo", "mappo"), ("masac", "masac"),
         ("maddpg", "maddpg"), ("vdn", "vdn"), ("qmix", "qmix")]
DEFAULT = {("ippo", "mappo"), ("iql", "qmix")}


@pytest.mark.parametrize("made_with,algorithm", [
    pytest.param(*cell, marks=() if cell in DEFAULT else pytest.mark.slow) for cell in CELLS
])
def test_a_plain_benchmarl_solo_checkpoint_serves_mates(tmp_path, made_with, algorithm, capsys):
    checkpoint = plain_benchmarl_checkpoint(tmp_path / "users_run", made_with)
    experiment = _mates(tmp_path, algorithm, checkpoint)
    assert "solo phase" not in capsys.readouterr().out  # nothing trained for it
    assert experiment.model_config.checkpoint == str(checkpoint)
    experiment.run()
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)["loss_agents"]
    networks = ("actor_network_params.", "value_network_params.", "local_value_network_params.")

    def network_and_tensor(name):  # e.g. ("value", "mlp.params.0.weight"); IQL's Q-network is VDN's and QMIX's local one
        return ("actor" if name.startswith("actor_") else "value"), name[name.index("mlp."):]

    # keyed by network too: DDPG's actor and Q-network have tensors of the same name
    policy = {network_and_tensor(k): v for k, v in state.items() if k.startswith(networks) and "mlp.params" in k}
    loss = experiment.losses["agents"]
    frozen = {n: p for n, p in loss.named_parameters() if "backbone.model." in n and not p.requires_grad
              and n.startswith(networks)}
    assert frozen
    for name, param in frozen.items():  # the user's policy, bit for bit, after training
        assert torch.equal(param, policy[network_and_tensor(name)]), name


@pytest.mark.parametrize("algorithm", ["mappo", pytest.param("iddpg", marks=pytest.mark.slow)])
def test_a_plain_benchmarl_checkpoint_of_another_task_is_refused_on_its_shapes(tmp_path, algorithm):
    checkpoint = plain_benchmarl_checkpoint(tmp_path / "users_run", "ippo" if algorithm == "mappo" else algorithm,
                                            task="vmas/discovery")
    with pytest.raises(CheckpointError, match=r"Shape mismatch: tensor 'mlp.params.0.weight' is \(256, 18\) but tensor "
                                              r"'.*' of the solo actor in .* is \(256, 19\): the checkpoint's network reads 19 features, this run's "
                                              r"observation gives 18 .*Point solo.checkpoint"):
        _mates(tmp_path, algorithm, checkpoint)
    assert not list(tmp_path.glob("*/checkpoints/*.pt"))  # nothing trained
