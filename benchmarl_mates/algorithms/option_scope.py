"""Where each option of this package means something, and which values switch learning off:
one table (:data:`OPTION_SCOPES`), consulted by the prerequisite step's option checks,
which the run's plan (``plan.py``) runs before anything trains (:func:`check_scopes`),
each refusal one line naming the option and the fix.

An option set where it means nothing is refused (``+algorithm.critic_warmup_frames`` under
IPPO, ``model.train_head=true`` on an actor), unless a run could set it for every method (a
scale's ``solo.*``): then the set-up says in one line that it is not read (the plan judges
each ``solo.*`` option given on the command line finer: what of the run reads it). A value that
switches learning off or cannot mean what it says is refused (a warm-up as long as the run:
the actor never trains; one that is not a whole number of batches), or,
where one could want it, said in one line (``algorithm.critic_coef=0``: the critic never
trains, as a test of a shared encoder's actor-only gradient does). README's options table names every
option of the table (``tests/test_option_scope.py``).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional

from omegaconf import OmegaConf

from benchmarl_mates.conf_dir import CONF_DIR
from benchmarl_mates.losses import LossDescription, NO_CRITIC

#: the settings nodes of the algorithm configs, with the methods that read them
NODES = {"solo": "a method that holds the solo network (or PegMARL, whose demonstrations come from it)",
         "expert": "R2BC", "r2bc": "R2BC", "pegmarl": "PegMARL"}


@dataclass(frozen=True)
class RunFacts:
    """What decides where an option means something: the algorithm (its registry name and
    description), its config, the experiment (its model configs and frames), and whether
    the run reads a solo network."""

    algorithm: str
    description: LossDescription
    config: Any
    experiment: Any
    reads_solo: bool

    def has_field(self, name: str) -> bool:
        return name in {f.name for f in dataclasses.fields(self.config)}

    def frames(self) -> int:
        return self.experiment.config.get_max_n_frames(self.config.on_policy())


@dataclass(frozen=True)
class OptionScope:
    """One option: ``read`` its value in a run (``None``: not set), whether it ``applies``,
    where it does (``where``, in words), why a value is refused (``refused``: it switches
    learning off, or cannot mean what it says; the reason, or ``None``), and, where it stays
    allowed though it means nothing, the line that says so (``unread``)."""

    where: str
    read: Callable[[RunFacts], Any]
    applies: Callable[[RunFacts], bool]
    refused: Optional[Callable[[Any, RunFacts], Optional[str]]] = None
    unread: Optional[str] = None
    said: Optional[Callable[[Any, RunFacts], Optional[str]]] = None


def _field(name: str) -> Callable[[RunFacts], Any]:
    """The config's ``name`` (a field, or a key added with ``+algorithm.<name>``)."""
    return lambda facts: getattr(facts.config, name, None)


def _node(name: str) -> Callable[[RunFacts], Any]:
    """The settings node's entries the user set: those that differ from its shipped defaults
    (``conf/<name>/default.yaml``; ``None``: none)."""
    defaults = OmegaConf.to_container(OmegaConf.load(CONF_DIR / name / "default.yaml"))

    def read(facts: RunFacts) -> Optional[Dict[str, Any]]:
        node = dict(getattr(facts.config, name, None) or {})
        return {k: v for k, v in node.items() if k not in defaults or v != defaults[k]} or None
    return read


def _warmup_refused(value: Any, facts: RunFacts) -> Optional[str]:
    if not isinstance(value, int) or value <= 0:
        return None
    if value >= facts.frames():
        return (f"holds the actor (and SAC's temperature) for the whole run of {facts.frames():,} frames: the policy "
                "would never train. Set it below the run's frames (experiment.max_n_frames), or 0 for no warm-up.")
    batch = facts.experiment.config.collected_frames_per_batch(facts.config.on_policy())
    if value % batch:  # the warm-up holds the updates of whole collected batches
        return (f"is not a whole number of batches of {batch:,} frames: the warm-up holds each batch's updates "
                f"whole, so it would hold {value // batch * batch:,} frames, not {value:,}. Set a multiple of "
                f"{batch:,} (e.g. {max(1, value // batch) * batch:,}), or 0 for no warm-up.")
    return None


def _critic_coef_said(value: Any, facts: RunFacts) -> Optional[str]:
    if value == 0:
        return (f"algorithm.critic_coef={value} weights the critic's loss by 0: the critic never trains (its "
                "parameters, counted below, get no gradient) and every advantage is read from a critic that knows "
                "nothing; BenchMARL's default is 1.0")
    return None


def _policy_head_said(value: Any, facts: RunFacts) -> Optional[str]:
    return (f"model.train_head=true under {facts.algorithm}: the policy is the Q-network, so its last layer, the "
            "single-agent policy's own, trains: partial fine-tuning of the solo policy, not MATES (whose solo "
            "policy stays frozen)") if value else None


#: option -> where it means something (see the module docstring)
OPTION_SCOPES: Dict[str, OptionScope] = {
    "model.train_head": OptionScope(
        where="under IQL, VDN and QMIX, whose policy is the Q-network (an actor's last layer is the single-agent "
              "policy's own, which stays frozen; MATES' value head is the critic's: critic_model.train_head)",
        read=lambda facts: getattr(facts.experiment.model_config, "train_head", None) or None,
        applies=lambda facts: facts.description.critic == NO_CRITIC,
        said=_policy_head_said),
    "critic_model.train_head": OptionScope(
        where="where the critic holds a solo network (MATES, MATES-NH, Solo)",
        read=lambda facts: getattr(facts.experiment.critic_model_config, "train_head", None),
        applies=lambda facts: hasattr(facts.experiment.critic_model_config, "train_head")),
    "algorithm.critic_warmup_frames": OptionScope(
        where="under ISAC, MAPPO, MASAC and MADDPG, whose critic can train first",
        read=_field("critic_warmup_frames"), applies=lambda facts: facts.has_field("critic_warmup_frames"),
        refused=_warmup_refused),
    "algorithm.critic_coef": OptionScope(
        where="under IPPO and MAPPO (PPO's critic loss weight)",
        read=_field("critic_coef"), applies=lambda facts: facts.has_field("critic_coef"), said=_critic_coef_said),
    "algorithm.alpha_lr": OptionScope(
        where="under ISAC and MASAC, which learn SAC's entropy temperature",
        read=_field("alpha_lr"), applies=lambda facts: facts.has_field("alpha_lr")),
    "algorithm.mixer_lr": OptionScope(
        where="under QMIX, whose mixer trains", read=_field("mixer_lr"), applies=lambda facts: facts.has_field("mixer_lr")),
    **{f"{node}.*": OptionScope(
        where=f"for {readers}", read=_node(node),
        applies=(lambda facts: facts.reads_solo) if node == "solo" else (lambda facts, n=node: facts.has_field(n)),
        # a scale or sweep may set solo.* for every method (e.g. solo.select): said, not refused
        unread="this method holds no solo network, so no solo setting is read" if node == "solo" else None)
       for node, readers in NODES.items()},
}


def _shown(value: Any) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k}={v}" for k, v in value.items())
    return str(value).lower() if isinstance(value, bool) else str(value)


def check_scopes(facts: RunFacts) -> List[str]:
    """Refuses an option set where it means nothing or at a value that switches learning off,
    returns the lines to say of those that stay allowed, and refuses a key the algorithm's config does
    not have (``+algorithm.<key>``), naming where it means something."""
    fields, lines = {f.name for f in dataclasses.fields(facts.config)}, []
    for key in sorted(set(vars(facts.config)) - fields):
        scope = OPTION_SCOPES.get(f"algorithm.{key}") or OPTION_SCOPES.get(f"{key}.*")
        where = f": it means something only {scope.where}" if scope else ""
        raise ValueError(f"algorithm.{key}={_shown(getattr(facts.config, key))}: {facts.algorithm} has no such option"
                         f"{where}. Drop it.")
    for option, scope in OPTION_SCOPES.items():
        value = scope.read(facts)
        if value is None:
            continue
        name = option.replace(".*", "")
        if not scope.applies(facts):
            if scope.unread:
                lines.append(f"{name} ({_shown(value)}): {scope.unread}")
                continue
            raise ValueError(f"{name}={_shown(value)}: it means something only {scope.where}, not under "
                             f"{facts.algorithm} with this method. Drop it.")
        reason = scope.refused(value, facts) if scope.refused else None
        if reason:
            raise ValueError(f"{name}={_shown(value)} {reason}")
        line = scope.said(value, facts) if scope.said else None
        if line:
            lines.append(line)
    return lines
