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
    "fraction": (lambda v: isinstance(v, Real) and not isinstance(v, bool) and 0 <= v < 1, "a number in [0, 1)", "0.3"),
    # what numpy's and torch's generators take
    "seed": (lambda v: isinstance(v, int) and not isinstance(v, bool) and 0 <= v < 2**32, "a whole number in [0, 2**32)", "0"),
    "text": (lambda v: isinstance(v, str) and v != "", "a name", "wfi_warehouse"),
}


def check_option(option: str, value: Any, rule: Any, optional: bool = False, example: Any = None) -> None:
    """Raises ``ValueError`` naming ``option`` unless ``value`` satisfies ``rule`` (a name of
    :data:`RULES`, or a tuple of the allowed values) or is ``None`` when ``optional``; the
    message's example is ``example`` if given, else the rule's."""
    if optional and value is None:
        return
    if isinstance(rule, tuple):
        if value not in rule:
            raise ValueError(f"{option}={value!r}: must be one of {', '.join(map(str, rule))}; "
                             f"e.g. {option}={rule[0] if example is None else example}.")
        return
    test, must, default_example = RULES[rule]
    example = default_example if example is None else example
    if not test(value):
        unset = " (or null: unset)" if optional else ""
        raise ValueError(f"{option}={value!r}: must be {must}{unset}; e.g. {option}={example}.")


def check_options(prefix: str, values: Mapping[str, Any], rules: Mapping[str, Any], optional=(),
                  examples: Optional[Mapping[str, Any]] = None) -> None:
    """:func:`check_option` for each ``name: rule`` of ``rules``, as ``<prefix>.<name>``, with
    ``examples[name]`` (e.g. the default) as the example where given."""
    for name, rule in rules.items():
        check_option(f"{prefix}.{name}", values[name], rule, optional=name in optional,
                     example=(examples or {}).get(name))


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
