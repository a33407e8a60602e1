"""A method added the way README.md says (its model module in ``models/`` and one line in
``methods.METHODS``, no other file) runs at CI size under IPPO and ISAC. In a fresh
interpreter, so that the throwaway model does not stay registered for the other tests."""
import json
import subprocess
import sys
import textwrap

MODULE = '''
"""MatesDeep: MATES whose adapter repeats its hidden layer, d -> 64 -> 64 -> d (a
throwaway method of the tests)."""
from dataclasses import dataclass

from benchmarl_mates.models.mates_mlp import MatesMlp, MatesMlpConfig


class MatesDeep(MatesMlp):
    """MatesMlp with ``adapter_depth`` copies of the adapter's hidden layers."""

    def __init__(self, adapter_depth, adapter_num_cells, **kwargs):
        super().__init__(adapter_num_cells=list(adapter_num_cells) * adapter_depth, **kwargs)


@dataclass
class MatesDeepConfig(MatesMlpConfig):
    registry_name = "mates_deep"
    adapter_depth: int = 2

    @staticmethod
    def associated_class():
        return MatesDeep
'''

RUN = '''
import json, sys
import benchmarl_mates.models
benchmarl_mates.models.__path__.append(sys.argv[1])  # the module "in models/"
from benchmarl_mates.methods import MATES_CRITIC, METHODS, Method
METHODS["mates_deep"] = Method(
    "MATES (deep adapter)", "mates_deep", "mates_deep", critic_options={"train_head": True, **MATES_CRITIC}
)  # the line in METHODS
import benchmarl_mates
benchmarl_mates.register()

import torch
from benchmarl_mates.accounting import experiment_parameter_counts
from benchmarl_mates.models.roles import loss_roles
from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.models.roles import FROZEN

report = {}
for algorithm in ("ippo", "isac"):
    experiment = experiment_from_overrides([
        f"algorithm={algorithm}", "model=mates_deep", "task=vmas/navigation", "experiment=ci",
        f"experiment.save_folder={sys.argv[2]}",
    ])
    loss = experiment.losses["agents"]
    roles = loss_roles(loss)
    before = {n: p.detach().clone() for n, p in loss.named_parameters()}
    experiment.run()
    changed = {n: not torch.equal(p, before[n]) for n, p in loss.named_parameters()}
    report[algorithm] = {
        "actor": type(experiment.model_config).__name__,
        "critic": type(experiment.critic_model_config).__name__,
        "depth": experiment.model_config.adapter_depth,
        "parts": experiment_parameter_counts(experiment)["agents"].parts,
        "frozen_changed": [n for n, r in roles.items() if r == FROZEN and changed[n]],
        "frozen_trainable": [n for n, r in roles.items() if r == FROZEN and dict(loss.named_parameters())[n].requires_grad],
        "adapters_unchanged": [n for n, r in roles.items() if r == "adapter" and not changed[n]],
        "d": experiment.observation_spec["agents", "observation"].shape[-1],
        "frames": experiment.total_frames,
    }
print("REPORT", json.dumps(report))
'''


def _adapter(d, cells=(64, 64)):
    widths = [d, *cells, d]
    return sum(a * b + b for a, b in zip(widths, widths[1:]))


def test_a_method_is_one_module_and_one_line(tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    (models / "mates_deep.py").write_text(textwrap.dedent(MODULE))
    (tmp_path / "runs").mkdir()
    done = subprocess.run(
        [sys.executable, "-c", RUN, str(models), str(tmp_path / "runs")],
        capture_output=True, text=True, timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.split("REPORT ", 1)[1])
    for algorithm, run in report.items():
        assert run["actor"] == run["critic"] == "MatesDeepConfig", algorithm
        assert run["depth"] == 2
        assert run["frames"] > 0
        assert run["frozen_changed"] == [] and run["frozen_trainable"] == [], algorithm
        assert run["adapters_unchanged"] == [], algorithm
        d = run["d"]
        # IPPO: the actor's and the critic's adapter; ISAC: the actor's and two Q adapters
        # (a Q-network reads the observation and the action)
        a = 2  # Navigation's continuous action
        expected = 2 * _adapter(d) if algorithm == "ippo" else _adapter(d) + 2 * _adapter(d + a)
        assert run["parts"]["adapter"] == expected, (algorithm, run["parts"])
