"""The plan of a run: what it reads, decided once from its composed config, before anything
trains, and read by every command that asks (the job check of ``benchmarl.run`` and of the
reproduce jobs, the check command, the aggregate's names of methods).

:func:`plan_of` builds a :class:`RunPlan` from a job config: the method, the algorithm and
the task; the algorithm's, the experiment's, the actor's and the critic's configs as
BenchMARL builds them (new objects: nothing composed is edited); the notes of the run's own
option checks (the same function the prerequisite step calls, so the check and a run refuse
alike); and, for every option the run was given, its **verdict**: what reads it, or why
nothing of this method x algorithm x weight source does. A run refuses an option that nothing
reads, before training; a reproduce job (a sweep gives some settings to every method) says
so and the aggregate leaves it out of the method's name.
"""
from __future__ import annotations

import dataclasses
import inspect
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

from omegaconf import DictConfig, OmegaConf

from benchmarl.models import model_config_registry
from benchmarl.hydra_config import (
    load_algorithm_config_from_hydra, load_experiment_config_from_hydra, load_model_config_from_hydra,
)

from benchmarl_mates.algorithms.common import model_lr
from benchmarl_mates.algorithms.option_scope import OPTION_SCOPES, RunFacts
from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.algorithms.pegmarl import PegMarl
from benchmarl_mates.algorithms.r2bc import R2bc
from benchmarl_mates.losses import DESCRIPTIONS, NO_CRITIC, SOLO_CRITIC
from benchmarl_mates.methods import label_of, METHODS
from benchmarl_mates.models.roles import SoloBackedConfig
from benchmarl_mates.models.solo_network import model_config_from_dict
from benchmarl_mates.digests import file_sha256
from benchmarl_mates.prerequisites.record import PLAN_FILE, PLAN_RECORD, PREREQUISITES_FILE, read_prerequisites
from benchmarl_mates.prerequisites.step import step_class
from benchmarl_mates.tasks.registry import PROFILES, profile_of

#: solo.* entries that only a solo phase reads (the multi-agent run never does)
SOLO_PHASE = ("select", "experiment", "algorithm", "retrain", "cache_dir")
#: the top-level nodes whose options are about the job, not what the run learns
JOB_NODES = ("hydra", "reproduce")


@dataclass(frozen=True)
class BuiltConfigs:
    """The configs as BenchMARL builds them from the job config (``config`` is the
    experiment's, as on BenchMARL's ``Experiment``)."""

    config: Any
    model_config: Any
    critic_model_config: Any


@dataclass(frozen=True)
class RunPlan:
    """What one run reads (see the module docstring). ``verdicts``: option as given ->
    ``(reader, None)`` or ``(None, why nothing reads it)``; ``values``: each given option's
    resolved value; ``notes``: the option checks' lines for the set-up."""

    method: str
    label: str
    algorithm: str
    task: str
    built: BuiltConfigs
    algorithm_config: Any
    values: Dict[str, Any] = field(default_factory=dict)
    verdicts: Dict[str, tuple] = field(default_factory=dict)
    notes: List[str] = field(default_factory=list)
    #: whether this package's option checks ran (they do for this package's algorithms)
    checked: bool = False
    #: the prerequisite runs it trains or reuses from the cache (``solo``, ``expert``), whose
    #: cache keys hold the run's experiment settings
    prerequisite_runs: tuple = ()

    def reads(self, option: str) -> bool:
        return self.verdicts.get(option, (None, None))[0] is not None

    def unread(self) -> Dict[str, str]:
        """Given options that nothing reads -> why."""
        return {k: why for k, (reader, why) in self.verdicts.items() if reader is None}

    def refuse_unread(self) -> None:
        """One line for the first given option nothing reads, naming it and the fix."""
        for option, why in self.unread().items():
            raise ValueError(f"{option}={_shown(self.values.get(option))}: nothing in this run reads it ({why}), so it "
                             "would change nothing. Drop it.")

    def rates(self) -> Dict[str, Optional[float]]:
        """``{"actor", "critic"}`` -> the learning rate their trainable tensors train at:
        ``model.lr`` and ``critic_model.lr``, each else ``experiment.lr``; the actor's where
        actor and critic share the solo network's encoder; the critic's ``None`` where none
        is built (the policy is the Q-network; R2BC's learner)."""
        actor = _rate(self.built.model_config, self.built.config)
        description = DESCRIPTIONS.get(self.algorithm)
        if (description is not None and description.critic == NO_CRITIC) or _is(self, R2bc):
            return {"actor": actor, "critic": None}
        return {"actor": actor, "critic": actor if _shares_encoder(self) else _rate(self.built.critic_model_config,
                                                                                      self.built.config)}

    def record(self) -> Dict[str, Any]:
        """The plan as plain data (``plan.json``): the method, algorithm and task, each given
        option with its verdict, the configs as built, the learning rates, the option checks'
        notes."""
        return {"method": self.method, "label": self.label, "algorithm": self.algorithm, "task": self.task,
                "rates": self.rates(),
                "options": {k: {"value": _plain(self.values.get(k)), "read_by": r, "unread": w}
                            for k, (r, w) in sorted(self.verdicts.items())},
                "built": {"actor": _fields(self.built.model_config), "critic": _fields(self.built.critic_model_config),
                          "algorithm": _fields(self.algorithm_config), "experiment": _fields(self.built.config)},
                "notes": list(self.notes)}


@dataclass(frozen=True)
class RecordedPlan:
    """A run's ``plan.json`` as read back: what its readers ask of a plan (its label, and
    whether it read an option)."""

    label: str
    verdicts: Dict[str, tuple]

    def reads(self, option: str) -> bool:
        return self.verdicts.get(option, (None, None))[0] is not None


def write_plan(plan: RunPlan, folder: str | Path) -> Path:
    """Writes ``plan`` to ``<folder>/plan.json`` (atomically); returns the path."""
    path = Path(folder) / PLAN_FILE
    write_text_atomically(path, json.dumps(plan.record(), indent=1, default=str))
    return path


def read_plan(folder: str | Path, model: Optional[str] = None,
              experiment: Optional[str | Path] = None) -> Optional[RecordedPlan]:
    """The plan a run recorded in ``folder`` (``None``: a run from before plans were written,
    whose plan its readers build again). Refused, naming the file and the fix: one whose
    sha256 is not the one its run recorded (``experiment``: the run's experiment folder, whose
    ``prerequisites.json`` holds it), gone where it was recorded, that cannot be read, or that
    names another method than ``model=<model>`` its ``.hydra`` record composed."""
    path = Path(folder) / PLAN_FILE
    recorded_digest = read_prerequisites(experiment).get(PLAN_RECORD, {}).get("sha256") if experiment else None
    if not path.is_file():
        if recorded_digest is not None:
            raise ValueError(f"{path} is gone, but the run recorded it ({Path(experiment) / PREREQUISITES_FILE}): "
                             "restore it (what the run read is decided there), or train the run again.")
        return None
    if recorded_digest is not None and file_sha256(path) != recorded_digest:
        raise ValueError(f"{path} is not the plan its run wrote (sha256 {recorded_digest[:12]}... in "
                         f"{Path(experiment) / PREREQUISITES_FILE}): it was changed since; restore it, or train the run "
                         "again.")
    fix = "it was cut or changed by hand; restore it, or delete it to have the plan built again from the run's .hydra"
    try:
        record = json.loads(path.read_text())
        verdicts = {k: (v["read_by"], v["unread"]) for k, v in record["options"].items()}
        recorded = RecordedPlan(str(record["label"]), verdicts)
    except (ValueError, KeyError, TypeError, AttributeError) as error:
        raise ValueError(f"{path} cannot be read ({type(error).__name__}: {error}): {fix}.") from None
    if model is not None and recorded.label != label_of(model):
        raise ValueError(f"{path} names the method {recorded.label!r}, but the run's .hydra record composed "
                         f"model={model} ({label_of(model)}): {fix}.")
    return recorded


def _rate(model_config: Any, experiment_config: Any) -> float:
    """The model's own learning rate (``algorithms.common.model_lr``), else the experiment's."""
    own = model_lr(model_config)
    return experiment_config.lr if own is None else own


def _fields(config: Any) -> Dict[str, Any]:
    """A config dataclass's fields as plain data (classes and other objects by their text)."""
    return {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(config)}


def _plain(value: Any) -> Any:
    return OmegaConf.to_container(value, resolve=True) if isinstance(value, DictConfig) else value


def _shown(value: Any) -> str:
    return str(value).lower() if isinstance(value, bool) else str(_plain(value))


def given_options(overrides: Sequence[str]) -> List[str]:
    """The option keys of Hydra override strings (``+a.b=1`` -> ``a.b``; deletions too)."""
    return [o.lstrip("+~").split("=", 1)[0] for o in overrides]


def plan_of(config: DictConfig, check: bool = True) -> RunPlan:
    """The plan of the job ``config`` (with its ``hydra`` node); raises ``ValueError`` with the
    option checks' one line where a run would refuse its options (``check=False``: a finished
    run's plan, whose options were checked when it ran)."""
    choices, overrides = config.hydra.runtime.choices, list(config.hydra.overrides.task)
    model, algorithm, task = choices["model"], choices["algorithm"], choices["task"]
    algorithm_config = load_algorithm_config_from_hydra(config.algorithm)
    built = BuiltConfigs(load_experiment_config_from_hydra(config.experiment), _model_config(config, "model"),
                         _model_config(config, "critic_model", algorithm))
    notes = []
    step = step_class(algorithm_config)
    if step is not None and check:  # this package's algorithm: the run's own option checks, on new configs
        notes = step(algorithm_config, built).check_settings()
    method = METHODS.get(model)
    label = label_of(model)
    plan = RunPlan(model, label, algorithm, task, built, algorithm_config, checked=step is not None and check)
    # a prerequisite's run trains (or is reused) exactly where its settings' select is read
    plan = dataclasses.replace(plan, prerequisite_runs=tuple(
        kind for kind, verdict in (("solo", _solo_verdict), ("expert", _expert_verdict))
        if verdict("select", plan, _node(plan, kind))[0] is not None))
    written = dict(zip(given_options(overrides), (o.partition("=")[2] for o in overrides)))
    for option in written:
        if option.split(".")[0] in JOB_NODES:  # the job's own (reproduce.figure, .out): fig3's and fig4's jobs of
            continue                           # one run share it, and write the same plan
        # a group's choice (algorithm=ippo) as written; an option at the value the run composed
        plan.values[option] = written[option] if "." not in option else OmegaConf.select(config, option, default=None)
        plan.verdicts[option] = _verdict(option, plan, method)
    plan.notes.extend(notes)
    return plan


def _model_config(config: DictConfig, node: str, algorithm: Optional[str] = None):
    """BenchMARL's model config of ``config[node]``; a key it does not have (``+model.foo=1``,
    a TypeError in the dataclass's words, deep in BenchMARL) refused in one line (one for a
    critic that ``algorithm`` never builds)."""
    try:
        return load_model_config_from_hydra(config[node])
    except TypeError as error:
        unknown = re.search(r"unexpected keyword argument '(\w+)'", str(error))
        if unknown is None:
            raise
        description = DESCRIPTIONS.get(algorithm)
        if description is not None and description.critic == NO_CRITIC:
            raise ValueError(f"{node}.{unknown[1]}: under {algorithm} the policy is the Q-network and no critic is "
                             f"built, so nothing reads {node}.*. Drop it.") from None
        name = config[node].get("name")
        fields = [f.name for f in dataclasses.fields(model_config_registry[name])] if name in model_config_registry else []
        raise ValueError(f"{node}.{unknown[1]}: the {node} ({name}) has no such option"
                         f"{': its options are ' + ', '.join(fields) if fields else ''}. Drop it or fix its "
                         "spelling.") from None


def _verdict(option: str, plan: RunPlan, method) -> tuple:
    """``(what reads option, None)`` or ``(None, why nothing does)``."""
    head, _, rest = option.partition(".")
    if not rest or head in ("task", "experiment", *JOB_NODES):
        return ({"task": "the task", "experiment": "the experiment"}.get(head, "the run"), None)
    critic = plan.built.critic_model_config
    description = DESCRIPTIONS.get(plan.algorithm)
    facts = RunFacts(plan.algorithm, description, plan.algorithm_config, plan.built,
                     reads_solo=bool(_solo_backed(plan))) if description else None
    scope = OPTION_SCOPES.get(option)
    if scope is not None and facts is not None and not scope.applies(facts):
        return None, f"it means something only {scope.where}"
    solo = _node(plan, "solo")
    if head == "critic_model":
        if description is not None and description.critic == NO_CRITIC:
            return None, f"under {plan.algorithm} the policy is the Q-network and no critic is built"
        if _is(plan, R2bc):
            return None, "R2BC's learner is an actor alone; its critic is never built"
        if rest == "lr" and _shares_encoder(plan):
            return None, (f"on {plan.task} actor and critic share the solo network's encoder, which one optimizer "
                          "trains at model.lr; set model.lr")
        if rest.split(".")[0] in ("train_head", "adapter_init", "adapter_input_norm", "checkpoint") and \
                solo.get("policy") and not solo.get("critic") and isinstance(critic, SoloBackedConfig):
            return None, "solo.policy came without solo.critic, so the critic is BenchMARL's MLP from scratch"
        return "the critic", None
    if head == "model":
        return "the actor", None
    if head == "solo":
        return _solo_verdict(rest.split(".")[0], plan, solo)
    if head in ("pegmarl", "expert", "r2bc"):
        if method is None or head not in method.settings:
            return None, f"{head}.* is read by {OPTION_SCOPES[f'{head}.*'].where[4:]} alone"
        if head == "expert":  # R2BC's expert: a checkpoint given, or its run
            return _expert_verdict(rest.split(".")[0], plan, _node(plan, "expert"))
        return f"{method.label}", None
    return "the algorithm" if head == "algorithm" else "the run", None


def _shares_encoder(plan: RunPlan) -> bool:
    """Whether actor and critic train as one (``algorithms/shared.py``, under IPPO): the
    task's solo network shares an encoder between them (POGEMA's ResNet), and the actor
    holds one (the Random policy's does not)."""
    if plan.algorithm != "ippo" or plan.task not in PROFILES or plan.method == "random":
        return False
    network = model_config_from_dict(profile_of(plan.task).solo_network()).associated_class()
    names = getattr(network, "shared_module_names", None)
    return isinstance(inspect.getattr_static(network, "shared_module_names", None), staticmethod) and bool(names())


def _is(plan: RunPlan, base: type) -> bool:
    return issubclass(plan.algorithm_config.associated_class(), base)


def _solo_backed(plan: RunPlan) -> List[SoloBackedConfig]:
    return [c for c in (plan.built.model_config, plan.built.critic_model_config) if isinstance(c, SoloBackedConfig)]


def _solo_verdict(entry: str, plan: RunPlan, solo: Dict[str, Any]) -> tuple:
    """Who reads ``solo.<entry>``: the actor and critic that take trained solo weights (an
    outside file's, a checkpoint's, or the solo phase's), the solo phase, or PegMARL's
    demonstrations (rolled out from the solo policy, cached in the solo cache); a method with
    no trained weights of its own never takes an outside file's."""
    actor = plan.built.model_config
    trained = [c for c in _solo_backed(plan) if not c.random_backbone]
    takes_outside = isinstance(actor, SoloBackedConfig) and not actor.random_backbone and not _is(plan, (PegMarl, R2bc))
    if entry in ("policy", "critic"):
        if not takes_outside:
            return None, (f"{plan.label} has no trained weights of its own for an outside network to give: its "
                          "networks start at random or are cloned from an expert")
        if entry == "critic" and not (isinstance(plan.built.critic_model_config, SoloBackedConfig)
                                      and DESCRIPTIONS[plan.algorithm].critic == SOLO_CRITIC):
            return None, f"under {plan.algorithm} no solo critic is read"
        return f"{plan.label}'s frozen {'policy' if entry == 'policy' else 'critic'}", None
    if solo.get("policy"):
        return None, f"solo.policy={solo['policy']} gives the solo networks, so no solo checkpoint or phase is read"
    if _is(plan, PegMarl):  # its demonstrations: the solo policy's, rolled out and cached in the solo cache
        if solo.get("checkpoint") and entry in ("cache_dir", "experiment", "algorithm"):
            return "PegMARL's demonstrations (their rollout, their cache)", None
        return _prerequisite_verdict("solo", entry, solo, needed=True, why="")
    unset = [c for c in trained if c.needs_solo_checkpoint() and c.checkpoint is None]
    why = ("every model that loads solo weights was given its checkpoint"
           if any(c.needs_solo_checkpoint() for c in trained) else f"{plan.label} loads no solo weights")
    return _prerequisite_verdict("solo", entry, solo, needed=bool(unset), why=why)


def _node(plan: RunPlan, name: str) -> Dict[str, Any]:
    """The algorithm config's settings node ``name`` (``solo``, ``expert``) as plain data."""
    return dict(_plain(OmegaConf.create(dict(getattr(plan.algorithm_config, name, None) or {}))))


def _expert_verdict(entry: str, plan: RunPlan, expert: Dict[str, Any]) -> tuple:
    """Who reads ``expert.<entry>``: R2BC's expert checkpoint, or its run."""
    if not _is(plan, R2bc):
        return None, "expert.* is read by R2BC alone"
    return _prerequisite_verdict("expert", entry, expert, needed=True, why="")


def _prerequisite_verdict(kind: str, entry: str, settings: Dict[str, Any], needed: bool, why: str) -> tuple:
    """Who reads ``<kind>.<entry>`` of a prerequisite the run ``needed`` (``why`` not):
    ``checkpoint`` is the prerequisite; the others (``SOLO_PHASE``) are read by its run
    alone, which does not run beside a given checkpoint."""
    run = "solo phase" if kind == "solo" else f"{kind} run"
    if not needed:
        return None, f"no {run} or {kind} checkpoint is read: {why}"
    if entry == "checkpoint":
        return f"the {kind} networks", None
    if entry in SOLO_PHASE:
        if settings.get("checkpoint"):
            return None, f"{kind}.checkpoint={settings['checkpoint']} is the {kind} policy, so no {run} trains"
        return f"the {run}", None
    return "the run", None
