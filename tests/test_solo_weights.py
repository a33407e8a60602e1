"""The solo weights reach the loss the same way from every source: where a built loss reads
them (TorchRL's functional copies, every SAC Q-slot, every target copy), its solo tensors
are bit-equal to the source's, for actors and critics, under every algorithm and every
method that starts from solo weights.

Sources: the solo phase (cached), a plain BenchMARL checkpoint (the same file without
this package's record), a factory ``package.module:function`` and a TorchScript file. The
expected values are read from the source itself (``torch.load`` of the checkpoint, the
factory called again, the TorchScript file loaded again), not through the package."""
import shutil

import pytest
import torch

from benchmarl_mates.compose import experiment_from_overrides

from conftest import outside_networks
from benchmarl_mates.models.roles import role_models


def _build(folder, algorithm, method, *extra):
    return experiment_from_overrides([f"algorithm={algorithm}", f"model={method}", "task=vmas/navigation", "experiment=ci",
                                      f"experiment.save_folder={folder}", *extra])

#: per algorithm: its solo phase's algorithm, where TorchRL keeps the policy and the critic
#: (``None``: BenchMARL's own, or none), and whether a stacked copy per Q-slot exists
LOSSES = {
    "ippo": ("ippo", "actor_network", "critic_network"),
    "mappo": ("ippo", "actor_network", None),
    "isac": ("isac", "actor_network", "qvalue_network"),
    "masac": ("isac", "actor_network", None),
    "iddpg": ("iddpg", "actor_network", "value_network"),
    "maddpg": ("iddpg", "actor_network", None),
    "iql": ("iql", "value_network", None),
    "vdn": ("iql", "local_value_network", None),
    "qmix": ("iql", "local_value_network", None),
}
#: where the solo phase's checkpoint keeps each network (by the solo phase's algorithm)
SOLO_PREFIXES = {
    "ippo": {"actor": "actor_network_params.", "critic": "critic_network_params."},
    "isac": {"actor": "actor_network_params.", "critic": "qvalue_network_params."},
    "iddpg": {"actor": "actor_network_params.", "critic": "value_network_params."},
    "iql": {"actor": "value_network_params."},
}
TARGETS = {"qvalue_network": "target_qvalue_network_params", "value_network": "target_value_network_params",
           "actor_network": "target_actor_network_params", "local_value_network": "target_local_value_network_params"}
DISCRETE = {"iql", "vdn", "qmix"}
SOURCES = ["cache", "plain", "factory", "torchscript"]
METHODS = ["mates", "mates_nh", "finetune", "solo"]


def _outside_overrides(outside, algorithm, source, method):
    given = outside_networks(outside, algorithm, source)
    overrides = [f"solo.policy={given['actor']}"]
    # MATES trains the critic's last layer, which a TorchScript module does not show: it has no solo.critic there
    if LOSSES[algorithm][2] is not None and not (source == "torchscript" and method == "mates"):
        overrides.append(f"solo.critic={given['critic']}")
    else:
        given.pop("critic")
    return overrides, given


def _expected(source, given, role, checkpoint, solo_algorithm):
    """``{name suffix: tensor}`` of the source's ``role`` network, read from the source."""
    if source in ("cache", "plain"):
        prefix = SOLO_PREFIXES[solo_algorithm][role]
        state = torch.load(checkpoint, map_location="cpu", weights_only=True)["loss_agents"]
        return {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix) and isinstance(v, torch.Tensor)
                and not k[len(prefix):].startswith("__")}
    if source == "factory":
        import solo_weights_factories

        module, factory = given[role].split(":")
        return dict(getattr(solo_weights_factories, factory)().named_parameters())
    return dict(torch.jit.load(given[role]).named_parameters())


def _one(expected, name):
    (match,) = [v for k, v in expected.items() if k == name or k.endswith("." + name) or name.endswith("." + k)]
    return match


GRID = [(s, a, m) for s in SOURCES for a in LOSSES for m in METHODS
        if not (m == "mates_nh" and a not in ("ippo", "isac", "iddpg"))
        and not (s == "torchscript" and m == "finetune")]  # refused: a script computes with its own references
#: the default suite: every source under ISAC (the re-sampled Q-slots) and IPPO, and every
#: algorithm from the factory; -m slow the rest of the grid
DEFAULT = {(s, a, m) for s, a, m in GRID if (a in ("isac", "ippo") and m in ("mates", "finetune"))
           or (s == "factory" and m == "mates")}


@pytest.mark.parametrize("source,algorithm,method", [
    pytest.param(*case, marks=() if case in DEFAULT else (pytest.mark.slow,)) for case in GRID
])
def test_the_loss_reads_the_sources_weights_bit_equal(tmp_path, outside, source, algorithm, method, capsys):
    solo_algorithm, policy, critic = LOSSES[algorithm]
    extra = ["experiment.prefer_continuous_actions=false"] if algorithm in DISCRETE else []
    given, checkpoint = {}, None
    if source in ("factory", "torchscript"):
        overrides, given = _outside_overrides(outside, algorithm, source, method)
        extra += overrides
    elif source == "plain":
        (tmp_path / "first").mkdir()
        cached = _build(tmp_path / "first", algorithm, method, *extra).algorithm.prerequisites["solo"]
        checkpoint = tmp_path / "plain" / "checkpoint_1200.pt"  # no run.json beside it: a user's own run
        checkpoint.parent.mkdir()
        shutil.copy(cached, checkpoint)
        extra.append(f"solo.checkpoint={checkpoint}")
    experiment = _build(tmp_path, algorithm, method, *extra)
    # one outside Q-network in every SAC slot: said at set-up where no per-slot adapter sets the slots apart
    said = "is one Q-network: each of SAC's 2 Q-slots starts as it" in capsys.readouterr().out
    assert said == (source in ("factory", "torchscript") and algorithm == "isac" and "critic" in given
                    and method not in ("mates", "mates_nh"))
    if source == "cache":
        checkpoint = experiment.algorithm.prerequisites["solo"]
    loss = experiment.losses["agents"]
    checked = 0
    for role, module in (("actor", policy), ("critic", critic)):
        if module is None or (source in ("factory", "torchscript") and role not in given):
            continue
        expected = _expected(source, given, role, checkpoint, solo_algorithm)
        online = getattr(loss, f"{module}_params").flatten_keys(".")
        target = getattr(loss, TARGETS[module], None) if module in TARGETS else None
        target = target.flatten_keys(".") if target is not None else None
        for path, model in role_models(getattr(loss, module)):
            prefix = f"{path}." if path else ""
            for inner, solo in model.solo_networks():
                for name, _ in solo.model.named_parameters():
                    value = online[f"{prefix}{inner}model.{name}"]
                    want = _one(expected, name)
                    slots = value.shape[0] if critic == "qvalue_network" and role == "critic" else None
                    for slot in range(slots) if slots else [None]:
                        have = value if slot is None else value[slot]
                        wanted = want if slot is None or source not in ("cache", "plain") else want[slot]
                        assert torch.equal(have, wanted.expand_as(have)), f"{role} {name} slot {slot}"
                        if target is not None:
                            copy = target[f"{prefix}{inner}model.{name}"]
                            assert torch.equal(copy if slot is None else copy[slot], have), f"target {name}"
                        checked += 1
    assert checked > 0
