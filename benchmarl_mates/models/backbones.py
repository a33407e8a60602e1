"""The solo network each task uses by default (``${mates_backbone:}`` in ``model=mates``):
BenchMARL's ``layers/mlp`` [256, 256] Tanh for VMAS, the Follower ResNet for POGEMA."""
from __future__ import annotations

from typing import Any, Dict

from omegaconf import DictConfig, OmegaConf

from benchmarl.models import MlpConfig
from benchmarl.utils import _read_yaml_config

from benchmarl_mates.conf_dir import CONF_DIR

RESOLVER = "mates_backbone"


def default_backbone(task_name: str) -> Dict[str, Any]:
    """The model config dict of the solo network for ``task_name`` ("env/task")."""
    if task_name.startswith("pogema/"):
        return _read_yaml_config(str(CONF_DIR / "model" / "layers" / "pogema_resnet.yaml"))
    return {"name": "mlp", **MlpConfig._load_from_yaml("mlp")}


def backbone_resolver(*, _root_: DictConfig) -> Dict[str, Any]:
    from benchmarl_mates.transfer.hydra_solo import task_name_of

    return default_backbone(task_name_of(_root_.task))


def register_resolver() -> None:
    if not OmegaConf.has_resolver(RESOLVER):
        OmegaConf.register_new_resolver(RESOLVER, backbone_resolver)
