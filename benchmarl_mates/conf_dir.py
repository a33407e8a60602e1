"""Where the package's Hydra configs are: ``conf/`` beside the package in the repository,
``benchmarl_mates/conf/`` in an installed wheel (``setup.py`` maps one to the other)."""
from pathlib import Path

_PACKAGE = Path(__file__).parent


def conf_dir(package: Path = _PACKAGE) -> Path:
    """The configs of the package folder ``package``: shipped inside it, or the source tree's."""
    shipped = package / "conf"
    return shipped if (shipped / "config.yaml").is_file() else package.parent / "conf"


CONF_DIR = conf_dir()


def layers_yaml(name: str) -> str:
    """``conf/model/layers/<name>.yaml``: the yaml of the model registered as ``name``."""
    return str(CONF_DIR / "model" / "layers" / f"{name}.yaml")
