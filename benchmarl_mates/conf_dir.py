"""Where the package's Hydra configs live once installed (``conf/`` in the repository)."""
from importlib.resources import files
from pathlib import Path

CONF_DIR = Path(str(files("benchmarl_mates.conf")))


def layers_yaml(name: str) -> str:
    """``conf/model/layers/<name>.yaml``: the yaml of the model registered as ``name``."""
    return str(CONF_DIR / "model" / "layers" / f"{name}.yaml")
