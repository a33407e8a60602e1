"""Where the package's Hydra configs live once installed (``conf/`` in the repository)."""
from importlib.resources import files
from pathlib import Path

CONF_DIR = Path(str(files("benchmarl_mates.conf")))
