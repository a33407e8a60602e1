"""Task enums of this package: their yaml lives in this package's ``conf/task``."""
from __future__ import annotations

from typing import Optional

from benchmarl.environments import Task

from benchmarl_mates.conf_dir import CONF_DIR


class PackageTask(Task):
    """A BenchMARL ``Task`` enum whose default yaml is ``conf/task/<env>/<task>.yaml``
    of this package (BenchMARL's ``get_from_yaml`` looks in BenchMARL's own conf)."""

    def get_from_yaml(self, path: Optional[str] = None):
        default = CONF_DIR / "task" / self.env_name() / f"{self.name.lower()}.yaml"
        return super().get_from_yaml(str(default) if path is None else path)
