"""Hints for command-line overrides that Hydra's grammar refuses in its own words, printed
before Hydra parses them (the package's search-path plugin runs first)."""
from __future__ import annotations

import re
import sys
from typing import List, Sequence

#: ``key=~...``: a value starting with ``~``, which Hydra's lexer refuses unquoted
_HOME_VALUE = re.compile(r"^(?P<key>\+{0,2}[A-Za-z_][\w.@/-]*)=(?P<value>~.*)$")


def path_override(key: str, value: str) -> str:
    """``key='value'``, quoted for Hydra's grammar, which refuses a path with non-ASCII letters
    or spaces unquoted: how a recorded path is passed back. In a quoted value a backslash is
    literal but before a quote or at the end, and ``${`` would be an interpolation: those
    are escaped."""
    escaped = re.sub(r"(\\*)'", lambda m: m[1] * 2 + "\\'", str(value))
    escaped = re.sub(r"(\\+)$", lambda m: m[1] * 2, escaped).replace("${", "\\${")
    return f"{key}='{escaped}'"


def home_hints(overrides: Sequence[str]) -> List[str]:
    """One line per override whose value starts with an unquoted ``~``, naming the setting,
    the path and the spelling that works (quoted for Hydra, ``~`` would reach BenchMARL's
    paths unexpanded: a folder named ``~``)."""
    hints = []
    for override in overrides:
        match = _HOME_VALUE.match(override)
        if match:
            key, value = match["key"], match["value"]
            hints.append(
                f"[benchmarl-mates] {override}: Hydra's override grammar does not take an unquoted ~ in a value "
                f"(its error follows). Write {key}=$HOME{value[1:]}: the shell expands it.")
    return hints


def print_home_hints(overrides: Sequence[str] = ()) -> None:
    """:func:`home_hints` of ``overrides`` (default: the command line), to stderr."""
    for hint in home_hints(overrides or sys.argv[1:]):
        print(hint, file=sys.stderr, flush=True)
