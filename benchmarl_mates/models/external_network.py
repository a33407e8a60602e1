"""A solo network trained outside BenchMARL: the user's own torch module, as the frozen
single-agent policy (or critic) behind MATES' adapter (``solo.policy``, ``solo.critic``).

``source`` is a TorchScript file (``torch.jit.save``; loaded with ``torch.jit.load``, which
runs no Python of the file) or a factory ``package.module:function`` called with no
arguments that returns a ``torch.nn.Module``. The module maps one agent's input (the
counterpart's observation, then, for a Q-critic, the action: BenchMARL's input keys
concatenated on the last dim) ``(batch, *input shape)`` to what BenchMARL's network outputs
there ``(batch, out)``: a continuous actor its loc and scale parameters (``2 x action
dims``), a discrete one a logit per action, a Q-network a value per action, a critic one
value. The output is checked against the action spec when the model is built. One module
serves every agent (a single-agent policy); the solo network's role (``models/solo_network.py``)
freezes its parameters.
"""
from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass, MISSING
from pathlib import Path

import torch
from tensordict import TensorDictBase
from torch import nn

from benchmarl.models.common import Model, ModelConfig

#: the backbone name of an external network (``model.backbone={name: external_network, source: ...}``)
EXTERNAL = "external_network"


class ExternalNetworkError(ValueError):
    """A ``solo.policy`` / ``solo.critic`` that cannot serve; the message names the source."""


def load_module(source: str, setting: str) -> nn.Module:
    """The module ``source`` names (see the module docstring); ``setting`` names it in errors."""
    path = Path(source).expanduser()
    if ":" not in source or path.suffix in (".pt", ".pth", ".ts") or path.exists():
        if not path.is_file():
            raise ExternalNetworkError(f"{setting}={source}: no such file; give a TorchScript file (torch.jit.save) "
                                       "or a factory as package.module:function.")
        try:
            return torch.jit.load(str(path), map_location="cpu")
        except (RuntimeError, ValueError) as error:
            raise ExternalNetworkError(
                f"{setting}={source} is not a TorchScript file ({str(error).splitlines()[0]}): save the module with "
                "torch.jit.save(torch.jit.script(module), path), or give a factory as package.module:function.") from None
    module_name, _, function = source.partition(":")
    try:
        factory = getattr(importlib.import_module(module_name), function)
    except (ImportError, AttributeError) as error:
        raise ExternalNetworkError(f"{setting}={source}: {type(error).__name__}: {error}. Give an importable "
                                   "package.module:function (on PYTHONPATH) that returns a torch.nn.Module.") from None
    module = factory()
    if not isinstance(module, nn.Module):
        raise ExternalNetworkError(f"{setting}={source} returned {type(module).__name__}, not a torch.nn.Module.")
    return module


@functools.lru_cache(maxsize=None)
def _say_once(line: str) -> None:
    print(line, flush=True)  # once per process: a model is built per network and group


class ExternalNetwork(Model):
    """The module of ``source``, applied per agent: ``(*batch, n_agents, *input) -> (*batch,
    n_agents, out)`` (inputs concatenated on the last dim where there are several).

    Args:
        source (str): see the module docstring.
        setting (str): the setting that gave ``source`` (for errors).
    """

    #: the network comes with its own weights: no solo checkpoint is read for it
    carries_weights = True

    def __init__(self, source: str, setting: str, **kwargs):
        super().__init__(**kwargs)
        if self.centralised or not self.input_has_agent_dim:
            raise ExternalNetworkError(f"{setting}={source}: a single-agent network reads one agent's input, "
                                       "but this model is a centralised one: use it as a decentralised actor or critic.")
        self.source = source
        module = load_module(source, setting).to(self.device)
        if isinstance(module, torch.jit.ScriptModule):
            # TorchRL's functional copy of a loss's networks cannot see a ScriptModule's
            # parameters: kept outside the module tree, frozen, moved with the model (_apply)
            for parameter in module.parameters():
                parameter.requires_grad_(False)
            self.__dict__["scripted"] = module
            _say_once(f"[benchmarl-mates] {setting}={source}: a TorchScript module of "
                      f"{sum(p.numel() for p in module.parameters()):,} parameters, frozen (outside the parameter "
                      "counts and every optimizer)")
        else:
            self.module = module
        leaves = [self.input_spec[key] for key in self.in_keys]
        self.image = len(leaves) == 1 and len(leaves[0].shape) > 2  # (n_agents, C, H, W): fed as it is
        size = leaves[0].shape[1:] if self.image else (sum(leaf.shape[-1] for leaf in leaves),)
        out = self.output_leaf_spec.shape[-1]
        with torch.no_grad():
            try:
                probe = self.network(torch.zeros(1, *size, device=self.device))
            except Exception as error:
                raise ExternalNetworkError(
                    f"{setting}={source} fails on an input of shape {[1, *size]} ({type(error).__name__}: "
                    f"{str(error).splitlines()[0] if str(error) else ''}): it must take (batch, *the counterpart's "
                    "observation shape), the action appended for a Q-critic.") from None
        if not isinstance(probe, torch.Tensor) or tuple(probe.shape) != (1, out):
            got = list(probe.shape) if isinstance(probe, torch.Tensor) else type(probe).__name__
            raise ExternalNetworkError(
                f"{setting}={source} maps an input of shape {[1, *size]} to {got}, but here BenchMARL's network gives "
                f"[1, {out}] ({'a value per action, or one value' if self.is_critic else 'a loc and a scale parameter per action dimension for continuous actions, a logit (or Q-value) per action for discrete ones'}): "
                "make the module's last layer that size for this run's algorithm and action type.")

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        inputs = [tensordict.get(key) for key in self.in_keys]
        x = inputs[0] if len(inputs) == 1 else torch.cat(inputs, dim=-1)
        per_agent = x.shape[: x.dim() - (3 if self.image else 1)]
        flat = x.reshape(-1, *x.shape[len(per_agent):])
        tensordict.set(self.out_key, self.network(flat).reshape(*per_agent, -1))
        return tensordict

    @property
    def network(self) -> nn.Module:
        """The user's module (a TorchScript one is held outside the module tree)."""
        return self.__dict__.get("scripted") or self.module

    def _apply(self, fn, *args, **kwargs):
        if "scripted" in self.__dict__:
            self.__dict__["scripted"]._apply(fn)
        return super()._apply(fn, *args, **kwargs)


@dataclass
class ExternalNetworkConfig(ModelConfig):
    """Config of :class:`ExternalNetwork`, the backbone ``solo.policy`` and ``solo.critic``
    set: ``{name: external_network, source: <file or package.module:function>, setting: <its setting>}``.
    Not in BenchMARL's model registry: it is no model to pick by ``model=``, only a solo
    network (``models/solo_network.model_config_from_dict`` knows it)."""

    source: str = MISSING
    setting: str = "model.backbone.source"

    @staticmethod
    def associated_class():
        return ExternalNetwork
