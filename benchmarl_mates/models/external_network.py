"""A solo network trained outside BenchMARL: the user's own torch module, as the frozen
single-agent policy (or critic) behind MATES' adapter (``solo.policy``, ``solo.critic``).

``source`` is a TorchScript file (``torch.jit.save``; loaded with ``torch.jit.load``, which
runs no Python of the file) or a factory ``package.module:function`` called with no
arguments that returns a ``torch.nn.Module``. The module maps one agent's input (the
counterpart's observation, then, for a Q-critic, the action: BenchMARL's input keys
concatenated on the last dim) ``(batch, *input shape)`` to what BenchMARL's network outputs
there ``(batch, out)``: a continuous actor its loc and scale parameters (``2 x action
dims``), a discrete one a logit per action, a Q-network a value per action, a critic one
value. The output is checked against the action spec when the model is built (finite, of the
right size, with the module in eval mode), and its tensors against the run's dtype. One
module serves every agent (a single-agent policy); the solo network's role
(``models/solo_network.py``) freezes it: its parameters, and its mode (eval whenever it runs).

A TorchScript module's parameters and buffers are kept, as the very same tensors, in a plain
module tree (:class:`ScriptedTensors`): TorchRL's functional copies, the parameter counts and
the run's checkpoint see them, though the script computes with its own references (so such a
module can only be frozen).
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
#: how many normal draws the build-time probe feeds the module beside an input of zeros
PROBE_DRAWS = 8


class ExternalNetworkError(ValueError):
    """A ``solo.policy`` / ``solo.critic`` that cannot serve; the message names the source."""


def load_module(source: str, setting: str) -> nn.Module:
    """The module ``source`` names (see the module docstring); ``setting`` names it in errors."""
    path = Path(source).expanduser()
    if ":" not in source or path.suffix in (".pt", ".pth", ".ts") or path.exists():
        if not path.is_file():
            what = "a folder, not a file" if path.is_dir() else "no such file"
            raise ExternalNetworkError(f"{setting}={source}: {what}; give a TorchScript file (torch.jit.save) "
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
    try:
        module = factory()
    except Exception as error:
        raise ExternalNetworkError(f"{setting}={source}: the factory raised {type(error).__name__}: "
                                   f"{_first_line(error)}. Fix the factory so that it returns a torch.nn.Module "
                                   "when called with no arguments.") from error
    if not isinstance(module, nn.Module):
        raise ExternalNetworkError(f"{setting}={source} returned {type(module).__name__}, not a torch.nn.Module.")
    return module


def _first_line(error: BaseException) -> str:
    return str(error).splitlines()[0] if str(error) else "no message"


@functools.lru_cache(maxsize=None)
def _say_once(line: str) -> None:
    print(line, flush=True)  # once per process: a model is built per network and group


def check_dtype(module: nn.Module, source: str, setting: str) -> None:
    """Refuses a module whose floating tensors are not of the run's dtype (torch's default)."""
    wanted = torch.get_default_dtype()
    other = [(name, t.dtype) for name, t in [*module.named_parameters(), *module.named_buffers()]
             if t.is_floating_point() and t.dtype != wanted]
    if other:
        name, dtype = other[0]
        raise ExternalNetworkError(
            f"{setting}={source} holds {str(dtype).replace('torch.', '')} tensors ('{name}'"
            f"{f' and {len(other) - 1} more' if len(other) > 1 else ''}), but the run computes in "
            f"{str(wanted).replace('torch.', '')}: convert the module (module.float()) before saving it or in the factory.")


class ScriptedTensors(nn.Module):
    """A TorchScript module's parameters and buffers, on the script's own storage, under
    their names in a plain module tree (parameters as frozen ``nn.Parameter`` s: a loaded
    script shows plain tensors); calling it runs the script. Its mode is the script's."""

    def __init__(self, scripted: torch.jit.ScriptModule):
        super().__init__()
        self.__dict__["scripted"] = scripted  # outside the tree: TorchRL cannot copy a ScriptModule
        self._hold()
        self.train(scripted.training)

    def _hold(self) -> None:
        """Holds each of the script's tensors here (again where a move gave it new storage);
        the script's own references are frozen too (it can only run frozen)."""
        scripted = self.__dict__["scripted"]
        for kind, named in (("_parameters", scripted.named_parameters()), ("_buffers", scripted.named_buffers())):
            for name, tensor in named:
                tensor.requires_grad_(False)
                *path, leaf = name.split(".")
                holder = self
                for part in path:
                    holder = holder._modules.setdefault(part, nn.Module())
                held = getattr(holder, kind).get(leaf)
                if held is None or held.device != tensor.device or held.data_ptr() != tensor.data_ptr():
                    getattr(holder, kind)[leaf] = (nn.Parameter(tensor, requires_grad=False) if kind == "_parameters"
                                                   else tensor)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.__dict__["scripted"](x)

    def train(self, mode: bool = True) -> "ScriptedTensors":
        self.__dict__["scripted"].train(mode)
        return super().train(mode)

    def _apply(self, fn, *args, **kwargs):
        self.__dict__["scripted"]._apply(fn)  # the script's own references; then held here again
        self._hold()
        return self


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
        self.source, self.setting = source, setting
        module = load_module(source, setting)
        check_dtype(module, source, setting)
        #: a TorchScript module computes with its own references: it cannot train
        self.scripted = isinstance(module, torch.jit.ScriptModule)
        if self.scripted:
            module = ScriptedTensors(module)
            _say_once(f"[benchmarl-mates] {setting}={source}: a TorchScript module of "
                      f"{sum(p.numel() for p in module.parameters()):,} parameters (held in the run's checkpoint)")
        self.module = module.to(self.device)
        leaves = [self.input_spec[key] for key in self.in_keys]
        self.image = len(leaves) == 1 and len(leaves[0].shape) > 2  # (n_agents, C, H, W): fed as it is
        size = leaves[0].shape[1:] if self.image else (sum(leaf.shape[-1] for leaf in leaves),)
        out = self.output_leaf_spec.shape[-1]
        mode = self.module.training
        self.module.eval()  # as it runs frozen: batch statistics and dropout off
        # zeros, then a seeded batch of normal draws (a generator of its own: the run's random
        # state is untouched): a module that is finite only at the origin is caught here too
        draws = torch.randn(PROBE_DRAWS, *size, generator=torch.Generator().manual_seed(0)).to(self.device)
        with torch.no_grad():
            try:
                probe = self.module(torch.zeros(1, *size, device=self.device))
                drawn = self.module(draws)
            except Exception as error:
                raise ExternalNetworkError(
                    f"{setting}={source} fails on an input of shape {[1, *size]} in eval mode ({type(error).__name__}: "
                    f"{_first_line(error)}): it must take (batch, *the counterpart's "
                    "observation shape), the action appended for a Q-critic.") from None
        self.module.train(mode)
        if not isinstance(probe, torch.Tensor) or tuple(probe.shape) != (1, out):
            got = list(probe.shape) if isinstance(probe, torch.Tensor) else type(probe).__name__
            raise ExternalNetworkError(
                f"{setting}={source} maps an input of shape {[1, *size]} to {got}, but here BenchMARL's network gives "
                f"[1, {out}] ({'a value per action, or one value' if self.is_critic else 'a loc and a scale parameter per action dimension for continuous actions, a logit (or Q-value) per action for discrete ones'}): "
                "make the module's last layer that size for this run's algorithm and action type.")
        for outputs, what in ((probe, f"an input of zeros of shape {[1, *size]}"),
                              (drawn, f"{PROBE_DRAWS} inputs of shape {[1, *size]} drawn from a standard normal")):
            if not torch.isfinite(outputs).all():
                raise ExternalNetworkError(
                    f"{setting}={source} gives non-finite outputs ({outputs[~torch.isfinite(outputs)][:4].tolist()}) "
                    f"on {what}: check its weights and its forward (NaN or inf) before using it as the solo network.")

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        inputs = [tensordict.get(key) for key in self.in_keys]
        x = inputs[0] if len(inputs) == 1 else torch.cat(inputs, dim=-1)
        per_agent = x.shape[: x.dim() - (3 if self.image else 1)]
        flat = x.reshape(-1, *x.shape[len(per_agent):])
        tensordict.set(self.out_key, self.module(flat).reshape(*per_agent, -1))
        return tensordict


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
