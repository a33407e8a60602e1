"""The paper's methods that are a model choice (``model=<name>``): which registered model
the actor and the critic are, the options each sets, and the algorithms it runs under.
Adding a method: its model module in ``models/`` (if it needs a new model) and one line
in :data:`METHODS`; everything else is generated from that line.

``register()`` stores, for every method, the Hydra nodes ``model/<method>`` (the actor: its
model's ``layers/<actor>`` node plus its options, bringing ``critic_for/<method>/<algorithm>``
and the runnable default experiment ``experiment/mates.yaml``), ``model/critic_for/<method>/
<algorithm>`` (the critic under that algorithm: the method's own where the algorithm's
critic is decentralised, BenchMARL's MLP from scratch with a learning rate of its own
(``layers/critic_mlp``) where it is centralised, ``layers/mlp`` where the policy is the
Q-network and no critic is built), and for every algorithm the method runs under
``mates_variant/<method>/<algorithm>``, which the primary config includes
(``conf/config.yaml``): this package's algorithm class (which prepares the models and keeps
frozen tensors out of the optimizers), and the method's settings nodes. Where the policy is the
Q-network (IQL, VDN, QMIX), MATES trains its adapter alone.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, Mapping, Optional, Tuple

from omegaconf import MISSING

from benchmarl_mates.losses import CENTRALISED_CRITIC, DESCRIPTIONS, NO_CRITIC, SOLO_CRITIC

#: every BenchMARL algorithm with a decentralised actor (algorithms/variants.py)
ALL_ALGORITHMS: Tuple[str, ...] = tuple(DESCRIPTIONS)
#: those with a solo critic, whose value head MATES trains and MATES-NH does not: MATES-NH
#: means something there alone (a centralised critic trains from scratch; a Q-value policy's
#: last layer is the policy's own, which MATES never trains)
SOLO_HEAD_ALGORITHMS: Tuple[str, ...] = tuple(n for n, d in DESCRIPTIONS.items() if d.critic == SOLO_CRITIC)
#: the critic every method has where the algorithm's is never built (the Q-value policies):
#: BenchMARL's own
PLAIN_CRITIC = "layers/mlp"
#: the critic where the algorithm's is centralised: BenchMARL's MLP from scratch, with a
#: learning rate of its own (``critic_model.lr``, by default the actor's ``model.lr``)
CENTRALISED_CRITIC_MODEL = "layers/critic_mlp"


@dataclass
class RunSchema:
    """Types of the run's own top-level fields, so that a bad ``seed=...`` is named.
    ``solo``: the method's solo settings node if it has one; a setting given for every
    method (``conf/scale/*.yaml``) is kept, unused, by one without (R2BC)."""

    seed: int = 0
    solo: Optional[Dict[str, Any]] = MISSING


def follows_actor(*fields: str) -> Dict[str, str]:
    """Critic options that take the actor's value, so that ``model.<field>=...`` sets both."""
    return {name: f"${{model.{name}}}" for name in fields}


#: what a MATES critic takes from its actor (``model.adapter_init=plain`` changes both)
MATES_CRITIC = follows_actor("adapter_init", "adapter_input_norm", "lr", "check_finite")


@dataclass(frozen=True)
class Method:
    """``label``: the paper's name of the method (figures, Table I); ``actor``, ``critic``:
    the registered models they are (``model=layers/<name>``), with the options
    ``actor_options`` and ``critic_options`` set on them; ``algorithms``: BenchMARL's names
    of those it runs under; ``algorithm``: the algorithm classes' prefix
    (``<algorithm>_<ippo|isac|...>_config``);
    ``settings``: the settings nodes the algorithm reads. A method named ``layers/<model>``
    is that model itself (its node brings its critic)."""

    label: str
    actor: str = ""
    critic: str = ""
    actor_options: Mapping[str, Any] = field(default_factory=dict)
    critic_options: Mapping[str, Any] = field(default_factory=dict)
    algorithms: Tuple[str, ...] = ALL_ALGORITHMS
    algorithm: str = "mates"
    settings: Tuple[str, ...] = ("solo",)


FROM_SCRATCH = {"random_backbone": True}
HIDE_NEIGHBOURS = {"mask_neighbours": True}

METHODS: Dict[str, Method] = {
    # pi_solo(a | C_phi(o)): the frozen solo actor behind a trainable adapter; the critic
    # V_solo(C_V(o)) (ISAC: Q_solo(C_Q(o, a))) has its own adapter and trains its value head
    "mates": Method("MATES", "mates", "mates", critic_options={"train_head": True, **MATES_CRITIC}),
    # MATES with the critic's value head frozen too
    "mates_nh": Method(
        "MATES-NH", "mates", "mates", critic_options={"train_head": False, **MATES_CRITIC},
        algorithms=SOLO_HEAD_ALGORITHMS,
    ),
    # the paper's Solo: the frozen solo networks, N_i shown as the single-agent counterpart shows it
    "solo": Method("Solo", "frozen_backbone", "frozen_backbone", HIDE_NEIGHBOURS, HIDE_NEIGHBOURS),
    # Solo reading the real N_i through the solo network's never-trained weights for it
    "solo_visible": Method("Solo (N_i visible)", "frozen_backbone", "frozen_backbone"),
    # the solo networks, all of them trained from the solo weights
    "finetune": Method("Full fine-tuning", "finetune", "finetune", critic_options=follows_actor("lr")),
    # uniform random actions (ablation); the critic never acts and nothing trains
    "random": Method("Random policy", "random_policy", "frozen_backbone", critic_options=FROM_SCRATCH),
    # the adapter's architecture alone, from scratch (ablation)
    "adapter_only": Method("Adapter-only", "adapter_only", "adapter_only", critic_options=follows_actor("lr")),
    # MATES on a frozen randomly initialised network, seeded by the experiment; no solo phase
    "frozen_random": Method(
        "Frozen random backbone", "mates", "mates", FROM_SCRATCH,
        {"train_head": True, **FROM_SCRATCH, **MATES_CRITIC},
    ),
    # Classic MARL on POGEMA: the Follower ResNet, its encoder shared by actor and critic
    "layers/pogema_resnet": Method("Classic MARL", algorithms=("ippo",)),
    # the Classic MARL networks with PegMARL's shaped rewards
    "pegmarl": Method(
        "PegMARL", "finetune", "finetune", FROM_SCRATCH, {**FROM_SCRATCH, **follows_actor("lr")},
        algorithms=("ippo", "isac"), algorithm="pegmarl", settings=("solo", "pegmarl"),
    ),
    # a fresh Classic MARL actor cloned from the round-robin expert's labels; BenchMARL
    # composes a critic, which is never built
    "r2bc": Method(
        "R2BC", "finetune", "finetune", FROM_SCRATCH, FROM_SCRATCH,
        algorithms=("ippo", "isac"), algorithm="r2bc", settings=("expert", "r2bc"),
    ),
}
#: the model choice of Classic MARL on the VMAS tasks: BenchMARL's own, no entry above
CLASSIC_VMAS = "layers/mlp"


def model_level_methods() -> Dict[str, Method]:
    """The methods that differ from Classic MARL in the model alone (the expert-guided
    baselines change training, and POGEMA's Classic network is Classic MARL)."""
    return {n: m for n, m in METHODS.items() if m.algorithm == "mates" and not n.startswith("layers/")}


def check_method_algorithm(model: str, algorithm: str) -> None:
    """Refuses ``model=<method>`` under an algorithm it does not run under, naming those it does."""
    method = METHODS.get(model)
    if method is None or model.startswith("layers/") or algorithm in method.algorithms:
        return
    if model == "mates_nh" and algorithm in DESCRIPTIONS and DESCRIPTIONS[algorithm].critic == NO_CRITIC:
        why = (f"MATES-NH differs from MATES only in the solo critic's value head, and under {algorithm} "
               "the policy is the Q-network, whose last layer is the single-agent policy's own, which MATES "
               "never trains: MATES there trains the adapter alone, which is what MATES-NH would be: use model=mates")
    elif model == "mates_nh" and algorithm in DESCRIPTIONS:
        why = (f"MATES-NH differs from MATES only in the solo critic's value head, and under "
               f"{algorithm} the critic is BenchMARL's centralised one, trained from scratch: use model=mates")
    elif algorithm in DESCRIPTIONS:
        why = f"{method.label} is the paper's baseline under IPPO and ISAC only"
    else:
        why = f"{algorithm} is not one of the algorithms this package adapts ({', '.join(ALL_ALGORITHMS)})"
    raise ValueError(
        f"model={model} does not run under algorithm={algorithm}: {why}. It runs under "
        f"algorithm={'|'.join(method.algorithms)}."
    )


#: the settings nodes some method reads (``Method.settings``)
SETTINGS_NODES = ("solo", "expert", "r2bc", "pegmarl")


def label_of(model: str) -> str:
    """The paper's name of the method ``model=<model>`` (Classic MARL for BenchMARL's own)."""
    method = METHODS.get(model)
    return method.label if method else ("Classic MARL" if model == CLASSIC_VMAS else model)


def settings_node_hints(overrides) -> list:
    """One line per ``<node>.*`` override whose method reads no such node (``model=r2bc
    solo.policy=...``, ``model=layers/mlp solo.select=...``), which Hydra refuses in its own
    words ("Missing mandatory value: solo"); printed before Hydra's error."""
    model = next((o.split("=", 1)[1] for o in overrides if o.startswith("model=")), None)
    if model is None:
        return []
    method = METHODS.get(model)
    reads = set(method.settings) if method is not None and not model.startswith("layers/") else set()
    label = label_of(model) if model in METHODS or model == CLASSIC_VMAS else f"model={model}"
    hints = []
    for override in overrides:
        node = override.lstrip("+~").split(".", 1)[0]
        # +<node>.key adds the node, and the run's plan refuses it; but solo is the run schema's, unset (MISSING)
        # where the method has none, and Hydra fails on it either way
        added = override.startswith("+") and node != "solo"
        if "." in override.split("=", 1)[0] and node in SETTINGS_NODES and node not in reads and not added:
            where = f"it reads {', '.join(f'{n}.*' for n in sorted(reads))}" if reads else "it reads no settings node"
            hints.append(f"[benchmarl-mates] {override}: {label} reads no {node}.* setting ({where}; Hydra's error "
                         f"follows): drop it.")
    return hints


def actor_node(name: str, method: Method) -> dict:
    """The ``model/<name>`` node: the actor's model, its options, its critic and experiment."""
    return {
        "defaults": [
            f"layers/{method.actor}@_here_",
            "_self_",
            {"override /model@_global_.critic_model": f"critic_for/{name}/${{algorithm}}"},
            {"override /experiment@_global_.experiment": "mates"},
        ],
        **method.actor_options,
    }


def critic_node(method: Method, algorithm: str) -> dict:
    """The ``model/critic_for/<name>/<algorithm>`` node: the critic's model and its options
    under ``algorithm`` (BenchMARL's own critic where it is not the solo critic)."""
    if algorithm in DESCRIPTIONS and DESCRIPTIONS[algorithm].critic == CENTRALISED_CRITIC:
        return {"defaults": [f"/model/{CENTRALISED_CRITIC_MODEL}@_here_", "_self_"], "lr": "${oc.select:model.lr,null}"}
    if algorithm in DESCRIPTIONS and DESCRIPTIONS[algorithm].critic == NO_CRITIC:
        return {"defaults": [f"/model/{PLAIN_CRITIC}@_here_", "_self_"]}
    return {"defaults": [f"/model/layers/{method.critic}@_here_", "_self_"], **method.critic_options}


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
