"""Type and range checks of the options this package owns, run when their config objects
are made (model configs at composition, settings nodes and algorithm fields when the
algorithm is built, before any prerequisite run), each error naming the option and a fix.

A rule is one of :data:`RULES`; ``check_options(prefix, values, rules)`` applies them.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from numbers import Real
from typing import Any, Dict, Mapping, Optional

def _whole(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(v) -> bool:
    """A finite real number (nan and inf pass no range test they could mean)."""
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)


#: rule -> (test, what the option must be, an example value)
RULES = {
    "bool": (lambda v: isinstance(v, bool), "true or false", "true"),
    "count": (lambda v: _whole(v) and v >= 1, "a whole number >= 1", "10"),
    "frames": (lambda v: _whole(v) and v >= 0, "a whole number >= 0", "0"),
    "number": (_number, "a finite number", "0.0"),
    "positive": (lambda v: _number(v) and v > 0, "a number > 0", "5e-4"),
    "nonnegative": (lambda v: _number(v) and v >= 0, "a number >= 0", "0.3"),
    "fraction": (lambda v: _number(v) and 0 <= v < 1, "a number in [0, 1)", "0.3"),
    "unit": (lambda v: _number(v) and 0 <= v <= 1, "a number in [0, 1]", "0.9"),
    "rate": (lambda v: _number(v) and 0 < v <= 1, "a number in (0, 1]", "0.005"),
    # hidden widths of an MLP: [] is a single linear layer
    "widths": (lambda v: isinstance(v, (list, tuple)) and all(_whole(w) and w >= 1 for w in v),
               "a list of whole numbers >= 1", "[64]"),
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


#: BenchMARL experiment fields whose range has a meaning, beyond the counts
EXPERIMENT_RULES = {
    "lr": "positive", "adam_eps": "positive", "gamma": "unit", "polyak_tau": "rate",
    "clip_grad_val": "positive", "hard_target_update_frequency": "count",
    "exploration_eps_init": "unit", "exploration_eps_end": "unit", "exploration_anneal_frames": "frames",
    "max_n_iters": "count", "max_n_frames": "count", "off_policy_init_random_frames": "frames",
    "off_policy_prb_alpha": "nonnegative", "off_policy_prb_beta": "nonnegative",
    "evaluation_interval": "count", "checkpoint_interval": "frames", "keep_checkpoints_num": "count",
}
#: of those, the ones BenchMARL reads ``null`` in as "unset"
EXPERIMENT_OPTIONAL = ("clip_grad_val", "exploration_anneal_frames", "max_n_iters", "max_n_frames",
                       "keep_checkpoints_num")

#: BenchMARL algorithm fields (of any of its algorithms) whose range has a meaning; any other
#: number an algorithm has must still be finite
ALGORITHM_RULES = {
    "clip_epsilon": "positive", "entropy_coef": "nonnegative", "critic_coef": "nonnegative",
    "lmbda": "unit", "num_qvalue_nets": "count", "discrete_target_entropy_weight": "positive",
    "alpha_init": "positive", "min_alpha": "nonnegative", "max_alpha": "positive",
    "mixing_embed_dim": "count",
}
ALGORITHM_OPTIONAL = ("min_alpha", "max_alpha")


#: examples for the experiment fields' errors where the rule's own would mislead
EXPERIMENT_EXAMPLES = {"max_n_frames": 600000, "max_n_iters": 100, "evaluation_interval": 120000,
                       "gamma": 0.99, "polyak_tau": 0.005, "exploration_eps_end": 0.01}


def check_experiment(config, prefix: str = "experiment") -> None:
    """BenchMARL's experiment fields, as ``<prefix>.<field>``: the counts (>= 1) and every
    field whose range has a meaning (:data:`EXPERIMENT_RULES`)."""
    values: Dict[str, Any] = dataclasses.asdict(config)
    check_options(prefix, values, {name: "count" for name in EXPERIMENT_COUNTS})
    rules = {name: rule for name, rule in EXPERIMENT_RULES.items() if name in values}
    check_options(prefix, values, rules, optional=EXPERIMENT_OPTIONAL, examples=EXPERIMENT_EXAMPLES)


def trained_frames(config, on_policy: bool, prefix: str = "experiment", run: str = "This run") -> int:
    """The frames BenchMARL trains on: its iterations (``ceil(budget / batch)``) times the
    collected batch. A budget that is no whole number of batches is rounded up, as BenchMARL
    does, and said in one line naming ``<prefix>.max_n_frames`` and the batch."""
    budget = config.get_max_n_frames(on_policy)
    if budget is None or budget <= 0:
        raise ValueError(f"{run} would train on {budget} frames: set a positive {prefix}.max_n_frames "
                         f"(or {prefix}.max_n_iters).")
    batch = config.collected_frames_per_batch(on_policy)
    frames = config.get_max_n_iters(on_policy) * batch
    if frames != budget:
        kind = "on" if on_policy else "off"
        _say_once(f"[benchmarl-mates] {prefix}.max_n_frames={budget} is not a whole number of collected batches "
              f"({prefix}.{kind}_policy_collected_frames_per_batch={batch}): {run.lower()} trains {frames} frames "
              f"({frames // batch} iteration{'s' if frames // batch > 1 else ''}), as BenchMARL rounds up")
    return frames


@functools.lru_cache(maxsize=None)
def _say_once(line: str) -> None:
    """Prints ``line`` once per process (the solo phase's experiment is checked again when built)."""
    print(line, flush=True)


def check_algorithm(config, prefix: str = "algorithm") -> None:
    """A BenchMARL algorithm config's fields, as ``<prefix>.<field>``: those of
    :data:`ALGORITHM_RULES` in their range, every other number finite (``target_entropy``
    may be ``auto``)."""
    values: Dict[str, Any] = dataclasses.asdict(config)
    rules = {name: rule for name, rule in ALGORITHM_RULES.items() if name in values}
    for name, value in values.items():
        if name not in rules and isinstance(value, Real) and not isinstance(value, bool):
            rules[name] = "number"
    check_options(prefix, values, rules, optional=ALGORITHM_OPTIONAL, examples=_yaml_defaults(type(config)))


def _yaml_defaults(config_class: type) -> Dict[str, Any]:
    """The defaults of the nearest config class in ``config_class``'s bases whose yaml
    BenchMARL reads (a MATES variant has none of its own), else ``{}``."""
    for base in config_class.__mro__:
        try:
            return {k: v for k, v in dataclasses.asdict(base.get_from_yaml()).items() if v is not None}
        except Exception:  # no yaml of this name (or a user's class without one): the next base
            continue
    return {}
