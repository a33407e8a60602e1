"""Where the package's Hydra configs are: ``conf/`` beside the package in the repository,
``benchmarl_mates/conf/`` in an installed wheel (``setup.py`` maps one to the other)."""
from pathlib import Path

_SHIPPED = Path(__file__).parent / "conf"
#: the wheel's configs if they are there (a folder holding the primary config), else the source tree's
CONF_DIR = _SHIPPED if (_SHIPPED / "config.yaml").is_file() else Path(__file__).parents[1] / "conf"


def layers_yaml(name: str) -> str:
    """``conf/model/layers/<name>.yaml``: the yaml of the model registered as ``name``."""
    return str(CONF_DIR / "model" / "layers" / f"{name}.yaml")
