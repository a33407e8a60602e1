"""Hydra search-path plugin: lets unmodified ``benchmarl.run`` / ``benchmarl.evaluate`` find MATES.

Hydra imports this module for every Hydra app, so it stays light: the package is
imported (and registers its models, algorithms and tasks) only for BenchMARL's app.
"""
from hydra.core.config_search_path import ConfigSearchPath, SearchPathQuery
from hydra.plugins.search_path_plugin import SearchPathPlugin

MATES_CONF = "pkg://benchmarl_mates.conf"


def _is_benchmarl_conf(path: str) -> bool:
    # ``python -m benchmarl.run`` gives a directory .../benchmarl/conf, the compose API
    # pkg://benchmarl.conf
    return path == "pkg://benchmarl.conf" or path.replace("\\", "/").rstrip("/").endswith(
        "/benchmarl/conf"
    )


class MatesSearchPathPlugin(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        paths = [element.path for element in search_path.get_path()]
        benchmarl_conf = [path for path in paths if _is_benchmarl_conf(path)]
        if not benchmarl_conf or MATES_CONF in paths:
            return
        from benchmarl_mates import register

        register()
        # Ahead of BenchMARL's conf: our primary config.yaml shadows BenchMARL's
        # (same defaults plus the per-actor critic, experiment and variant hooks).
        search_path.prepend(
            provider="benchmarl-mates",
            path=MATES_CONF,
            anchor=SearchPathQuery(path=benchmarl_conf[0]),
        )
