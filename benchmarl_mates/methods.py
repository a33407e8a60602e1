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
from typing import Dict, Tuple


@dataclass(frozen=True)
class Method:
    """``critic``: the ``model@critic_model`` choice; ``algorithms``: BenchMARL's names."""

    critic: str
    algorithms: Tuple[str, ...] = ("ippo", "isac")


METHODS: Dict[str, Method] = {
    "mates": Method("critic_for/mates"),
    "mates_nh": Method("critic_for/mates_nh"),
    "solo": Method("critic_for/solo"),
    "finetune": Method("critic_for/finetune"),
    "random": Method("critic_for/random"),
    "adapter_only": Method("critic_for/adapter_only"),
    "frozen_random": Method("critic_for/frozen_random"),
    # Classic MARL on POGEMA: the Follower ResNet's encoder is shared by actor and critic
    "layers/pogema_resnet": Method("layers/pogema_resnet", ("ippo",)),
}


def variant_node(method: Method, algorithm: str) -> dict:
    """The ``mates_variant/<method>/<algorithm>`` node (package ``_global_``)."""
    return {
        "defaults": [
            f"/algorithm/mates_{algorithm}_config@algorithm",
            {"/solo": "default"},
            "_self_",
        ],
        # solo.* (conf/solo/default.yaml) as the algorithm's SoloSettings
        "algorithm": {
            "solo": {key: f"${{solo.{key}}}" for key in ("checkpoint", "experiment", "cache_dir", "retrain")}
        },
    }
