"""Device bugs caught on a CPU-only machine: every method's policy moved to the ``meta`` device
leaves no tensor behind; its policy, batch processing and loss run on the CPU with ``meta`` as
the default device (a tensor made without ``device=`` lands there and raises against the
CPU's); ``cpu:0`` (a device that differs from ``cpu`` yet runs here) as
the sampling or buffer device: the cache key ignores it, buffers follow BenchMARL's rule, the
evaluator and the inspection rebuild a run on its own devices; every ``torch.load`` maps
to a device and every rollout of a policy casts."""
import ast
import copy
from pathlib import Path

import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides
from benchmarl_mates.methods import METHODS, model_level_methods
from conftest import ci_overrides

PACKAGE = Path(__file__).parents[1] / "benchmarl_mates"
META = torch.device("meta")
DISCRETE = ["experiment.prefer_continuous_actions=false"]

#: every method under IPPO, its solo_view start, and MATES under every other algorithm
CASES = [
    *((m, "ippo", []) for m in model_level_methods() if "ippo" in METHODS[m].algorithms),
    ("mates", "ippo", ["model.adapter_init=solo_view"]),
    *(("mates", a, DISCRETE if a in ("iql", "vdn", "qmix") else []) for a in ("mappo", "isac", "masac", "iddpg",
                                                                             "maddpg", "iql", "vdn", "qmix")),
]


def _build(tmp_path, method, algorithm, extra):
    overrides = ci_overrides(tmp_path, method, "vmas/navigation", *extra)
    overrides[0] = f"algorithm={algorithm}"
    return experiment_from_overrides(overrides)


def _tensors_off(module: torch.nn.Module, device: torch.device):
    """Every tensor a module of ``module`` holds (parameters, buffers, plain attributes)
    that is not on ``device``."""
    found = []
    for path, child in module.named_modules():
        for name, value in vars(child).items():
            values = value.items() if name in ("_parameters", "_buffers") else [(name, value)]
            for key, tensor in values:
                if isinstance(tensor, torch.Tensor) and tensor.device != device:
                    found.append(f"{path}.{key}: {tensor.device}")
    return found


@pytest.mark.parametrize("method,algorithm,extra", CASES, ids=[f"{a}-{m}{'-' + e[0] if e and e != DISCRETE else ''}"
                                                               for m, a, e in CASES])
def test_a_policy_loss_and_batch_processing_make_no_tensor_off_their_inputs_device(tmp_path, method, algorithm, extra):
    experiment = _build(tmp_path, method, algorithm, extra)
    moved = copy.deepcopy(experiment.policy).to(META)
    assert _tensors_off(moved, META) == []
    group = "agents"
    with torch.no_grad():
        batch = experiment.test_env.rollout(4, policy=experiment.policy, auto_cast_to_device=True).unsqueeze(0)
    reset = experiment.test_env.reset()
    # everything on the CPU, the default device meta: a tensor made without device= (or from
    # a Python number) lands on meta and raises against the CPU ones it meets
    with torch.device(META):
        acted = experiment.policy(reset)
        processed = experiment.algorithm.process_batch(group, batch)
        losses = experiment.losses[group](processed.reshape(-1))
    assert acted.get((group, "action")).device.type == "cpu"
    values = [v for k, v in losses.items() if k.startswith("loss")]
    assert values and all(v.device.type == "cpu" and torch.isfinite(v).all() for v in values)


def test_the_solo_view_masks_move_with_the_model(tmp_path):
    experiment = _build(tmp_path, "solo", "ippo", [])
    views = [m for m in experiment.policy.modules() if type(m).__name__ == "SoloView"]
    assert views, "model=solo shows N_i through a SoloView"
    moved = copy.deepcopy(experiment.policy).to(META)
    assert all(v.neighbours.device == META and v.fill.device == META
               for v in moved.modules() if type(v).__name__ == "SoloView")
    # not state: the checkpoints of runs made before are unchanged
    assert not any("neighbours" in k or k.endswith(".fill") for k in experiment.policy.state_dict())


def test_the_cache_key_ignores_the_devices_and_says_where_the_entry_trained(tmp_path, capsys):
    plain = _build(tmp_path, "mates", "ippo", []).model_config.checkpoint
    capsys.readouterr()
    elsewhere = _build(tmp_path, "mates", "ippo", ["experiment.sampling_device=cpu:0", "experiment.buffer_device=cpu:0",
                                                   "experiment.train_device=cpu:0"])
    assert elsewhere.model_config.checkpoint == plain
    assert "solo phase reused" in capsys.readouterr().out
    import json

    record = json.loads((Path(plain).parents[2] / "run.json").read_text())
    assert set(record["devices"]) == {"sampling_device", "train_device", "buffer_device"}
    # not in the key, but recorded: a solo phase trained again elsewhere is another draw
    assert record["machine"]["torch_threads"] == torch.get_num_threads()
    assert record["machine"]["torch"] == torch.__version__ and record["machine"]["cpu"]
    assert record["machine"]["cpu_capability"] == torch.backends.cpu.get_cpu_capability()


def test_buffers_follow_benchmarls_rule_on_another_buffer_device(tmp_path):
    # off-policy: the replay buffer on experiment.buffer_device; R2BC's label dataset likewise
    isac = _build(tmp_path, "mates", "isac", ["experiment.buffer_device=cpu:0"])
    assert str(isac.replay_buffers["agents"].storage.device) == "cpu:0"
    r2bc = _build(tmp_path, "r2bc", "ippo", ["experiment.buffer_device=cpu:0"])
    assert str(r2bc.replay_buffers["agents"].storage.device) == "cpu:0"


def test_the_evaluator_and_the_inspection_keep_the_runs_devices_unless_told(tmp_path):
    from benchmarl_mates.evaluate import on_device

    run = ["algorithm=ippo", "model=mates", "experiment.sampling_device=cpu:0", "+experiment.buffer_device=cpu:0"]
    assert on_device(run, None) == run
    moved = on_device(run, "cpu")
    assert [o for o in moved if "device" in o] == [f"experiment.{d}_device=cpu" for d in ("sampling", "train", "buffer")]
    # a run folder's recorded overrides keep their devices (they were stripped before)
    from benchmarl_mates.evaluate import run_overrides

    folder = tmp_path / "run"
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "overrides.yaml").write_text("- algorithm=ippo\n- task=vmas/navigation\n- experiment.sampling_device=cpu:0\n")
    (folder / ".hydra" / "hydra.yaml").write_text(
        "hydra:\n  job: {config_name: config}\n  runtime: {choices: {algorithm: ippo, task: vmas/navigation}}\n")
    overrides, _ = run_overrides(folder)
    assert "experiment.sampling_device=cpu:0" in overrides
    built = experiment_from_overrides([*overrides, "model=mates", "experiment=ci", f"experiment.save_folder={tmp_path}"])
    assert built.config.sampling_device == "cpu:0"


def _calls(name):
    """``(file, call)`` for every call of an attribute ``name`` in the package's source."""
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == name:
                yield path.relative_to(PACKAGE.parent), node


def test_every_torch_load_maps_to_a_device_and_runs_no_code():
    loads = [(f, c) for f, c in _calls("load") if isinstance(c.func.value, ast.Name) and c.func.value.id == "torch"]
    assert loads
    for path, call in loads:
        keywords = {k.arg: k.value for k in call.keywords}
        assert "map_location" in keywords, f"{path}:{call.lineno}: torch.load without map_location"
        assert isinstance(keywords.get("weights_only"), ast.Constant) and keywords["weights_only"].value is True, (
            f"{path}:{call.lineno}: torch.load without weights_only=True")


def test_every_rollout_of_a_policy_casts_to_the_environments_device():
    rollouts = list(_calls("rollout"))
    assert rollouts
    for path, call in rollouts:
        if len(call.args) >= 2 or any(k.arg == "policy" for k in call.keywords):
            keywords = {k.arg: k.value for k in call.keywords}
            cast = keywords.get("auto_cast_to_device")
            assert isinstance(cast, ast.Constant) and cast.value is True, (
                f"{path}:{call.lineno}: a policy's rollout without auto_cast_to_device=True")
