"""Hydra search-path plugin: lets unmodified ``benchmarl.run`` / ``benchmarl.evaluate`` find MATES.

Hydra imports this module for every Hydra app, so it stays light: the package is
imported (and registers its models, algorithms and tasks) only for BenchMARL's app.
"""
from hydra.core.config_search_path import ConfigSearchPath, SearchPathQuery
from hydra.plugins.search_path_plugin import SearchPathPlugin

PROVIDER = "benchmarl-mates"


def _is_benchmarl_conf(path: str) -> bool:
    # ``python -m benchmarl.run`` gives a directory .../benchmarl/conf, the compose API
    # pkg://benchmarl.conf
    return path == "pkg://benchmarl.conf" or path.replace("\\", "/").rstrip("/").endswith(
        "/benchmarl/conf"
    )


class MatesSearchPathPlugin(SearchPathPlugin):
    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        elements = search_path.get_path()
        benchmarl_conf = [e.path for e in elements if _is_benchmarl_conf(e.path)]
        if not benchmarl_conf or any(e.provider == PROVIDER for e in elements):
            return
        import sys

        from benchmarl_mates import register
        from benchmarl_mates.conf_dir import CONF_DIR  # the source tree's conf/ or the wheel's
        from benchmarl_mates.methods import settings_node_hints
        from benchmarl_mates.override_hints import print_home_hints

        register()
        print_home_hints()  # before Hydra refuses such an override in its own words
        for hint in settings_node_hints(sys.argv[1:]):
            print(hint, file=sys.stderr, flush=True)
        # Ahead of BenchMARL's conf: our primary config.yaml shadows BenchMARL's
        # (same defaults plus the per-actor critic, experiment and variant hooks).
        search_path.prepend(
            provider=PROVIDER,
            path=f"file://{CONF_DIR}",
            anchor=SearchPathQuery(path=benchmarl_conf[0]),
        )
