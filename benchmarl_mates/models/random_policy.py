"""The random policy (ablation): uniformly random actions from the action spec; no
parameters, nothing trains. Evaluated like Solo, with deterministic actions too.

The model writes the actor's distribution parameters (BenchMARL's ``logits`` key), drawn
afresh for every agent and step so that even the distribution's deterministic action is
uniform:

- discrete actions: i.i.d. standard Gumbel logits; their argmax (and, nearly, a sample)
  is a uniform action;
- continuous actions: ``loc = atanh(u)``, ``u ~ U(-1, 1)`` per action dim, and a scale
  parameter of -20 (the smallest scale BenchMARL's mapping gives); BenchMARL's tanh-normal
  actor (``use_tanh_normal=True``, the default of IPPO and ISAC) maps ``tanh(loc)``
  linearly onto ``[low, high]``, so the action is uniform on the action space. A
  deterministic actor (DDPG's ``param``, one value per action dim) gets ``atanh(u)`` alone,
  which its tanh mapping (``use_tanh_mapping=True``, BenchMARL's default) maps likewise;
- Q-value policies (IQL, VDN, QMIX): the Gumbel values above as ``action_value``, whose
  argmax is a uniform action.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict

import torch
from tensordict import TensorDictBase

from benchmarl.models.common import Model

from benchmarl_mates.models.package_config import PackageModelConfig
from benchmarl_mates.models.roles import RoleModel

#: Keeps ``atanh`` finite; actions come within 1e-6 of the bounds.
_EDGE = 1.0 - 1e-6
_SMALLEST_SCALE = -20.0


class RandomPolicy(RoleModel, Model):
    """Writes random distribution parameters of the output spec's shape; no parameters."""

    def _perform_checks(self):
        super()._perform_checks()
        if self.is_critic:
            raise ValueError(
                "RandomPolicy is an actor; its critic is a frozen random network "
                "(model@critic_model=critic_for/random)."
            )

    def parameter_roles(self) -> Dict[str, str]:
        return {}

    def _forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = self.in_keys[0]
        observation = tensordict.get(key)
        device = observation.device  # the input's (a collector may run the policy elsewhere than training)
        batch = observation.shape[: observation.dim() - len(self.input_spec[key].shape)]
        shape = (*batch, *self.output_leaf_spec.shape)
        action = self.action_spec[self.agent_group, "action"]
        if action.domain == "discrete":
            uniform = torch.rand(shape, device=device).clamp_min(1e-20)
            out = -torch.log(-torch.log(uniform))  # Gumbel(0, 1)
        else:
            n = action.shape[-1]  # loc and scale (2n), or a deterministic actor's n
            u = (torch.rand((*shape[:-1], n), device=device) * 2 - 1) * _EDGE
            out = torch.atanh(u)
            if shape[-1] == 2 * n:
                out = torch.cat([out, torch.full_like(u, _SMALLEST_SCALE)], dim=-1)
        tensordict.set(self.out_key, out)
        return tensordict


@dataclass
class RandomPolicyConfig(PackageModelConfig):
    """Config of :class:`RandomPolicy`; yaml: ``conf/model/layers/random_policy.yaml``."""

    registry_name = "random_policy"

    @staticmethod
    def associated_class():
        return RandomPolicy
