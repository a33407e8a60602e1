"""The paper's methods that are a model choice (``model=<name>``): the critic each brings
and the algorithms it runs under. Adding a method: its model module in ``models/``, its
yamls (``conf/model/<name>.yaml`` for the actor, ``conf/model/critic_for/<name>.yaml``
for the critic), and one line here.

For every (method, algorithm) pair, ``register()`` stores the Hydra node
``mates_variant/<method>/<algorithm>`` that the primary config includes
(``conf/config.yaml``): it selects the method's critic, this package's algorithm class
(which prepares the models and keeps frozen tensors out of the optimizers), the ``solo``
node, and a default experiment that runs on a plain install (``experiment/mates.yaml``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

from omegaconf import MISSING


@dataclass
class RunSchema:
    """Types of the run's own top-level fields, so that a bad ``seed=...`` is named.
    ``solo``: the method's solo settings node if it has one; a setting given for every
    method (``conf/scale/*.yaml``) is kept, unused, by one without (R2BC)."""

    seed: int = 0
    solo: Optional[Dict[str, Any]] = MISSING


@dataclass(frozen=True)
class Method:
    """``label``: the paper's name of the method (figures, Table I); ``algorithms``:
    BenchMARL's names; ``algorithm``: the algorithm classes' prefix
    (``<algorithm>_<ippo|isac>_config``); ``settings``: the settings nodes the algorithm
    reads. The critic a method brings is named in its actor yaml (``conf/model/<name>.yaml``)."""

    label: str
    algorithms: Tuple[str, ...] = ("ippo", "isac")
    algorithm: str = "mates"
    settings: Tuple[str, ...] = ("solo",)


METHODS: Dict[str, Method] = {
    "mates": Method("MATES"),
    "mates_nh": Method("MATES-NH"),
    "solo": Method("Solo"),
    "solo_visible": Method("Solo (N_i visible)"),
    "finetune": Method("Full fine-tuning"),
    "random": Method("Random policy"),
    "adapter_only": Method("Adapter-only"),
    "frozen_random": Method("Frozen random backbone"),
    # Classic MARL on POGEMA: the Follower ResNet's encoder is shared by actor and critic
    "layers/pogema_resnet": Method("Classic MARL", ("ippo",)),
    "pegmarl": Method("PegMARL", algorithm="pegmarl", settings=("solo", "pegmarl")),
    "r2bc": Method("R2BC", algorithm="r2bc", settings=("expert", "r2bc")),
}
#: the model choice of Classic MARL on the VMAS tasks: BenchMARL's own, no entry above
CLASSIC_VMAS = "layers/mlp"


def model_level_methods() -> Dict[str, Method]:
    """The methods that differ from Classic MARL in the model alone (the expert-guided
    baselines change training, and POGEMA's Classic network is Classic MARL)."""
    return {n: m for n, m in METHODS.items() if m.algorithm == "mates" and not n.startswith("layers/")}


def variant_node(method: Method, algorithm: str) -> dict:
    """The ``mates_variant/<method>/<algorithm>`` node (package ``_global_``): the
    algorithm class and each settings node, copied whole into the algorithm config (a dict
    there, so that BenchMARL's reload can update it; the algorithm types and checks it)."""
    return {
        "defaults": [
            f"/algorithm/{method.algorithm}_{algorithm}_config@algorithm",
            *({f"/{name}": "default"} for name in method.settings),
            "/mates_run_schema",
            "_self_",
        ],
        # the whole node, so that a key it does not have (+pegmarl.<typo>=...) reaches the
        # algorithm, which refuses it (option_checks.settings_from)
        "algorithm": {name: f"${{{name}}}" for name in method.settings},
    }
