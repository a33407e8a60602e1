"""The Hydra configs live in ``conf/`` at the top of the repository and ship inside the
package as ``benchmarl_mates/conf`` (every folder of yaml files under it, found, not listed).
Everything else is in ``pyproject.toml``."""
from setuptools import find_namespace_packages, setup

CONF_PACKAGES = ["benchmarl_mates.conf", *(f"benchmarl_mates.conf.{p}" for p in find_namespace_packages("conf"))]

setup(
    packages=find_namespace_packages(include=["benchmarl_mates*", "hydra_plugins*"], exclude=["*__pycache__*"]) + CONF_PACKAGES,
    package_dir={"benchmarl_mates.conf": "conf"},
    package_data={package: ["*.yaml"] for package in CONF_PACKAGES},
)
