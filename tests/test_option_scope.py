"""The one table of where options mean something (``algorithms/option_scope.py``) against
README's options table and against the algorithm configs the package builds."""
import dataclasses
import re
from pathlib import Path

import pytest

from benchmarl_mates.algorithms.common import MATES_CONFIGS
from benchmarl_mates.algorithms.option_scope import NODES, OPTION_SCOPES

README = Path(__file__).resolve().parents[1] / "README.md"
#: where an option belongs to this table: a settings node, a MATES-only algorithm field, a head switch
OWNED = ("solo.", "expert.", "r2bc.", "pegmarl.")


def _readme_options():
    """The options the first cells of README's "## Options" table name, as the table keys them."""
    section = README.read_text().split("## Options", 1)[1].split("\n## ", 1)[0]
    names = set()
    for cell in re.findall(r"^\| (.+?) \|", section, flags=re.M):
        for option in re.findall(r"`\+?([a-z0-9_]+(?:\.[a-z0-9_]+)+)=", cell):
            node = option.split(".")[0]
            names.add(f"{node}.*" if f"{node}." in OWNED else option)
    return names


def test_readmes_options_table_names_every_option_of_the_table_and_no_other_it_owns():
    readme = _readme_options()
    assert set(OPTION_SCOPES) <= readme, sorted(set(OPTION_SCOPES) - readme)
    owned = {o for o in readme if o.endswith(".*") or o.endswith("train_head") or o.startswith("algorithm.")}
    assert owned <= set(OPTION_SCOPES), sorted(owned - set(OPTION_SCOPES))


@pytest.mark.parametrize("option", [o for o in OPTION_SCOPES if o.startswith("algorithm.")])
def test_an_algorithm_options_where_names_the_algorithms_whose_config_has_it(option):
    field = option.split(".", 1)[1]
    having = sorted(name for name, config in MATES_CONFIGS.items() if field in {f.name for f in dataclasses.fields(config)})
    where = OPTION_SCOPES[option].where
    assert having, option
    named = sorted(name for name in MATES_CONFIGS if re.search(rf"\b{name}\b", where, flags=re.I))
    assert named == having, (option, where)


def test_every_settings_node_is_in_the_table():
    assert {f"{node}.*" for node in NODES} <= set(OPTION_SCOPES)
