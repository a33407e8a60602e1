"""Type and range checks of the options this package owns, run when their config objects
are made (model configs at composition, settings nodes and algorithm fields when the
algorithm is built, before any prerequisite run), each error naming the option and a fix.

A rule is one of :data:`RULES`; ``check_options(prefix, values, rules)`` applies them.
"""
from __future__ import annotations

import dataclasses
from numbers import Real
from typing import Any, Dict, Mapping, Optional

#: rule -> (test, what the option must be, an example value)
RULES = {
    "bool": (lambda v: isinstance(v, bool), "true or false", "true"),
    "count": (lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1, "a whole number >= 1", "10"),
    "frames": (lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0, "a whole number >= 0", "0"),
    "positive": (lambda v: isinstance(v, Real) and not isinstance(v, bool) and v > 0, "a number > 0", "5e-4"),
    "nonnegative": (lambda v: isinstance(v, Real) and not isinstance(v, bool) and v >= 0, "a number >= 0", "0.3"),
}


def check_option(option: str, value: Any, rule: str, optional: bool = False) -> None:
    """Raises ``ValueError`` naming ``option`` unless ``value`` satisfies ``rule``
    (or is ``None`` when ``optional``)."""
    if optional and value is None:
        return
    test, must, example = RULES[rule]
    if not test(value):
        unset = " (or null: unset)" if optional else ""
        raise ValueError(f"{option}={value!r}: must be {must}{unset}; e.g. {option}={example}.")


def check_options(prefix: str, values: Mapping[str, Any], rules: Mapping[str, str], optional=()) -> None:
    """:func:`check_option` for each ``name: rule`` of ``rules``, as ``<prefix>.<name>``."""
    for name, rule in rules.items():
        check_option(f"{prefix}.{name}", values[name], rule, optional=name in optional)


def settings_from(node: str, settings_class: type, values: Optional[Mapping[str, Any]]):
    """``settings_class(**values)`` for the settings node ``node`` (e.g. ``pegmarl``), refusing
    keys the node does not have (a ``+pegmarl.<key>=...`` would otherwise be ignored)."""
    values = dict(values or {})
    known = [f.name for f in dataclasses.fields(settings_class)]
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ValueError(
            f"{node} has no option{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}: its options are "
            f"{', '.join(known)} (conf/{node}/default.yaml); remove the override or fix its spelling."
        )
    settings = settings_class(**values)
    settings.check(node)
    return settings


#: BenchMARL experiment fields that are counts; a zero one fails inside the first update
EXPERIMENT_COUNTS = (
    "on_policy_collected_frames_per_batch", "on_policy_n_envs_per_worker", "on_policy_n_minibatch_iters",
    "on_policy_minibatch_size", "off_policy_collected_frames_per_batch", "off_policy_n_envs_per_worker",
    "off_policy_n_optimizer_steps", "off_policy_train_batch_size", "off_policy_memory_size",
    "evaluation_episodes",
)


def check_experiment(config) -> None:
    """BenchMARL's experiment counts (>= 1) and learning rate (> 0), as ``experiment.<field>``."""
    values: Dict[str, Any] = dataclasses.asdict(config)
    check_options("experiment", values, {name: "count" for name in EXPERIMENT_COUNTS})
    check_option("experiment.lr", values["lr"], "positive")
