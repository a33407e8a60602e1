"""PegMARL (Yu et al. 2024, "Beyond Joint Demonstrations", arXiv 2403.08936) as MATES adapts it
(paper Sec. V-C): demonstrations of the same solo expert MATES transfers, discriminators
and policy shared by the homogeneous agents, shaping added to the native per-agent rewards.

Discriminators, each an MLP ``[64, 64]`` Tanh with one logit, shared by the agents:

- behaviour ``D(o, a)``: expert (o, a) -> 1, agent (o, a) -> 0;
- transition ``D_bar(o, a, o')``: expert (o, a, o') -> 1, agent (o, a, o') -> 0.

What they read (``pegmarl.discriminator_input``): ``full``, the whole observation
(o_i, N_i); ``own``, o_i alone (N_i's positions, from the task profile, dropped). The
demonstrations come from the single-agent counterpart, where N_i always reads "nobody
there", so a discriminator that reads N_i can tell agent from expert by the neighbours
alone and reward staying away from them instead of acting like the expert.

Both train with binary cross-entropy plus the gradient penalty of the reference
implementation, ``lambda * (||grad_x D(x)||_2 - 1)^2`` at random interpolations ``x``
between an expert and an agent sample (lambda = 10), with Adam; ``updates`` minibatches
of ``batch_size`` expert and agent samples each, every collected batch, before the batch
is shaped. Observations are flattened, discrete actions one-hot.

Shaping (PegMARL's Eq. for the reshaped reward, built here):

    r_hat_i = r_i - eta * D_bar(o_i, a_i, o_i') * log(1 - D(o_i, a_i))

with ``D`` and ``D_bar`` the sigmoid of the logits: the behaviour term rewards expert-like
(o, a), the transition term gates it by whether the step led where the expert's would.

The public reference code (PeihongYu/dm2) has two learners. Its DM2 learner
(``ippo_learner.py`` with ``GailDiscriminator``) shapes with one behaviour discriminator,
``r + coef * (log D - log(1 - D))``. Its PegMARL learner (``ippo_learner2.py`` with
``GailDiscriminator2``) uses both: ``r + coef * D_bar(o, a, o') * (log D - log(1 - D))``,
the behaviour logit gated by the transition discriminator's output. Built here instead is
the paper's ``-log(1 - D)`` form of the behaviour term (always >= 0; the logit can be
negative). Where the schedule differs from the reference's yaml (``gail_*``) and why:

- updates: the reference trains each discriminator ``gail_epoch`` = 120 times per
  training call, each on ``gail_batch_size`` = 64 random *episodes* (of a 1,024-episode
  agent buffer and the expert's episodes); here ``updates`` = 10 minibatches of
  ``batch_size`` = 256 *transitions* of the current batch, so that the discriminators
  cost a few percent of an iteration on 2 CPU cores, not more than the policy update;
- learning rate: the reference uses Adam's default 1e-3, here 3e-4 (fewer, smaller
  updates per batch at a lower rate keep the shaping from moving faster than the policy);
- ``coef`` (``eta`` here) was tuned per SMAC map there (0.05-0.4, 0.3 on 5v6); 0.3 here;
- actions: the reference feeds the discrete action index as one scalar, here one-hot
  (discrete) or the action vector (continuous); its config also carries
  ``gail_mask_ally_feats``, which its code never reads.

Only the rewards change: the policy and critic are the Classic MARL networks
(``model=pegmarl``), trained by BenchMARL's IPPO / ISAC unchanged. Logged every
iteration under ``train/<group>/pegmarl/``: both discriminators' losses and accuracies
on expert and agent samples, the mean shaping term and the mean native reward.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from torch import nn
from torchrl.modules import MLP


from benchmarl_mates.algorithms.classes import algorithm_classes
from benchmarl_mates.algorithms.variants import MatesIppo, MatesIppoConfig, MatesIsac, MatesIsacConfig
from benchmarl_mates.option_checks import check_options, settings_from
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of


@dataclass
class PegMarlSettings:
    """``pegmarl.*`` (``conf/pegmarl/default.yaml`` says what each is)."""

    eta: float = 0.3
    demonstrations: int = 10_000
    deterministic_demonstrations: bool = True
    updates: int = 10
    batch_size: int = 256
    hidden: int = 64
    gradient_penalty: float = 10.0
    lr: float = 3e-4
    discriminator_input: str = "full"

    def check(self, node: str) -> None:
        """Types and ranges, as ``<node>.<option>``."""
        check_options(node, vars(self), {
            "eta": "nonnegative", "demonstrations": "count", "deterministic_demonstrations": "bool",
            "updates": "count", "batch_size": "count", "hidden": "count", "gradient_penalty": "nonnegative",
            "lr": "positive",
        })
        if self.discriminator_input not in DISCRIMINATOR_INPUTS:
            raise ValueError(
                f"pegmarl.discriminator_input must be one of {DISCRIMINATOR_INPUTS}, got "
                f"'{self.discriminator_input}' (full: (o_i, N_i); own: o_i alone)."
            )


#: what the discriminators read: the whole observation (o_i, N_i), or o_i alone
DISCRIMINATOR_INPUTS = ("full", "own")


class Discriminator(nn.Module):
    """``(*batch, features) -> (*batch, 1)`` logit; one set of weights for every agent."""

    def __init__(self, features: int, hidden: int, device):
        super().__init__()
        self.net = MLP(
            in_features=features, out_features=1, num_cells=[hidden, hidden],
            activation_class=nn.Tanh, device=device,
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)

    def loss(self, expert: torch.Tensor, agent: torch.Tensor, penalty: float) -> Dict[str, torch.Tensor]:
        """BCE (expert 1, agent 0) plus the gradient penalty; with the accuracies."""
        expert_logit, agent_logit = self(expert), self(agent)
        bce = F.binary_cross_entropy_with_logits(
            expert_logit, torch.ones_like(expert_logit)
        ) + F.binary_cross_entropy_with_logits(agent_logit, torch.zeros_like(agent_logit))
        mix = torch.rand(expert.shape[0], 1, device=expert.device)
        between = (mix * expert + (1 - mix) * agent).requires_grad_(True)
        (grad,) = torch.autograd.grad(self(between).sum(), between, create_graph=True)
        gp = penalty * (grad.norm(2, dim=-1) - 1).pow(2).mean()
        return {
            "loss": bce + gp,
            "expert_accuracy": (expert_logit > 0).float().mean(),
            "agent_accuracy": (agent_logit < 0).float().mean(),
        }


class PegMarl:
    """Mixin before a MATES algorithm (``class PegMarlIppo(PegMarl, MatesIppo)``)."""

    def __init__(self, pegmarl: Dict[str, Any], **kwargs):
        self.settings = settings_from("pegmarl", PegMarlSettings, pegmarl)
        super().__init__(**kwargs)
        (group,) = self.group_map
        self.demonstrations = self.prepared.demonstrations  # the prerequisite step's
        continuous = self.experiment.continuous_actions
        self.observed = self._observed_features(group)
        observation = int(self.observed.sum())
        action = self.action_spec[group, "action"]
        self.n_actions = None if continuous else int(action.space.n)
        width = action.shape[-1] if continuous else self.n_actions
        # the expert's discriminator inputs, encoded once: (transitions, features) each
        self.expert_inputs = self._inputs(
            *(self.demonstrations[k].to(self.device) for k in ("observation", "action", "next_observation"))
        )
        self.behaviour = Discriminator(observation + width, self.settings.hidden, self.device)
        self.transition = Discriminator(2 * observation + width, self.settings.hidden, self.device)
        self.discriminator_optimizers = {
            name: torch.optim.Adam(d.parameters(), lr=self.settings.lr)
            for name, d in (("behaviour", self.behaviour), ("transition", self.transition))
        }
        sizes = {n: sum(p.numel() for p in d.parameters()) for n, d in (("behaviour", self.behaviour), ("transition", self.transition))}
        print(
            f"[benchmarl-mates] {group}: PegMARL discriminators, shared by the agents: "
            f"behaviour {sizes['behaviour']:,}, transition {sizes['transition']:,} "
            f"({len(self.demonstrations['observation']):,} expert transitions)",
            flush=True,
        )

    def _observed_features(self, group: str) -> torch.Tensor:
        """Which flattened observation features the discriminators read (a bool mask)."""
        shape = tuple(self.observation_spec[group, "observation"].shape[1:])
        if self.settings.discriminator_input == "full":
            return torch.ones(shape, dtype=torch.bool, device=self.device).flatten()
        task = task_name(self.experiment.task)
        neighbours = profile_of(task).neighbours
        if neighbours is None:
            raise ValueError(
                f"pegmarl.discriminator_input=own reads o_i without N_i, but the profile of "
                f"{task} does not say where N_i is: use pegmarl.discriminator_input=full."
            )
        return ~neighbours(dict(self.experiment.task.config), shape).flatten().to(self.device)

    def _inputs(self, observation, action, next_observation):
        """Flattened per-sample discriminator inputs ``(behaviour, transition)``."""
        n_dims = len(self.demonstrations["observation"].shape) - 1
        o = observation.flatten(-n_dims)[..., self.observed].float()
        o_next = next_observation.flatten(-n_dims)[..., self.observed].float()
        a = F.one_hot(action.long(), self.n_actions).float() if self.n_actions else action.float()
        return torch.cat([o, a], -1), torch.cat([o, a, o_next], -1)

    def process_batch(self, group: str, batch: TensorDictBase) -> TensorDictBase:
        """Trains the discriminators on this batch, shapes its rewards, then hands it to
        the learner (IPPO computes its advantages from the shaped rewards)."""
        if ("next", group, "reward") not in batch.keys(True, True):
            raise ValueError(
                f"PegMARL shapes each agent's native reward, but the task gives group "
                f"'{group}' no per-agent reward ('next', '{group}', 'reward')."
            )
        agent = [
            x.detach()  # the discriminators learn from the data, not through the policy
            for x in self._inputs(batch[group, "observation"], batch[group, "action"], batch["next", group, "observation"])
        ]
        logs = self._train_discriminators([x.flatten(0, -2) for x in agent], self.expert_inputs)
        with torch.no_grad():
            d = torch.sigmoid(self.behaviour(agent[0]))
            d_bar = torch.sigmoid(self.transition(agent[1]))
            shaping = -self.settings.eta * d_bar * torch.log1p(-d.clamp(max=1 - 1e-6))
        native = batch["next", group, "reward"]
        batch.set(("next", group, "reward"), native + shaping)
        logs.update({"shaping": shaping.mean(), "native_reward": native.mean()})
        values = torch.stack([v.detach().float().reshape(()) for v in logs.values()]).tolist()  # one host sync
        self.experiment.logger.log(
            {f"train/{group}/pegmarl/{k}": v for k, v in zip(logs, values)},
            step=self.experiment.n_iters_performed,
        )
        return super().process_batch(group, batch)

    def _train_discriminators(self, agent, expert) -> Dict[str, torch.Tensor]:
        """Trains both discriminators; their losses' means over the updates, on the device."""
        logs: Dict[str, torch.Tensor] = {}
        settings = self.settings
        for _ in range(settings.updates):
            i = torch.randint(len(agent[0]), (settings.batch_size,), device=self.device)
            j = torch.randint(len(expert[0]), (settings.batch_size,), device=self.device)
            for k, (name, d) in enumerate((("behaviour", self.behaviour), ("transition", self.transition))):
                out = d.loss(expert[k][j], agent[k][i], settings.gradient_penalty)
                optimizer = self.discriminator_optimizers[name]
                optimizer.zero_grad()
                out["loss"].backward()
                optimizer.step()
                for key, value in out.items():
                    logs[f"{name}_{key}"] = logs.get(f"{name}_{key}", 0.0) + value.detach() / settings.updates
        return logs


PegMarlIppo, PegMarlIppoConfig = algorithm_classes(
    "PegMarlIppo", (PegMarl, MatesIppo), MatesIppoConfig, __name__,
    "PegMARL with BenchMARL's IPPO as learner: the batch is shaped before GAE.", nodes=("pegmarl",))
PegMarlIsac, PegMarlIsacConfig = algorithm_classes(
    "PegMarlIsac", (PegMarl, MatesIsac), MatesIsacConfig, __name__,
    "PegMARL with BenchMARL's ISAC as learner: the batch is shaped when collected.", nodes=("pegmarl",))
