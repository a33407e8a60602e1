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
    """``critic``: the ``model@critic_model`` choice; ``algorithms``: BenchMARL's names;
    ``algorithm``: the algorithm classes' prefix (``<algorithm>_<ippo|isac>_config``);
    ``settings``: the settings nodes the algorithm reads."""

    critic: str
    algorithms: Tuple[str, ...] = ("ippo", "isac")
    algorithm: str = "mates"
    settings: Tuple[str, ...] = ("solo",)


METHODS: Dict[str, Method] = {
    "mates": Method("critic_for/mates"),
    "mates_nh": Method("critic_for/mates_nh"),
    "solo": Method("critic_for/solo"),
    "solo_visible": Method("critic_for/solo_visible"),
    "finetune": Method("critic_for/finetune"),
    "random": Method("critic_for/random"),
    "adapter_only": Method("critic_for/adapter_only"),
    "frozen_random": Method("critic_for/frozen_random"),
    # Classic MARL on POGEMA: the Follower ResNet's encoder is shared by actor and critic
    "layers/pogema_resnet": Method("layers/pogema_resnet", ("ippo",)),
    "pegmarl": Method("critic_for/pegmarl", algorithm="pegmarl", settings=("solo", "pegmarl")),
    "r2bc": Method("critic_for/r2bc", algorithm="r2bc", settings=("expert", "r2bc")),
}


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
