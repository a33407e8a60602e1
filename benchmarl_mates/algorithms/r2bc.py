"""R2BC (Mattson et al. 2025, arXiv 2510.18085, Round-Robin Behaviour Cloning) as MATES
adapts it (paper Sec. V-C): the expert is the Classic MARL policy of the same task and
algorithm, frozen; the learner is one freshly initialised, parameter-shared actor of the
Classic architecture, trained by behaviour cloning only (no critic, no reward).

- Expert: a cached prerequisite run of Classic MARL on the multi-agent task (``expert.*``:
  its experiment overrides, cache, retrain), or ``expert.checkpoint=<path>``; checked
  against the run like the solo checkpoint.
- Round robin (collection only): in each episode of each environment one agent acts with
  the expert's deterministic action, the others with the learner. The controlled agent is
  ``(episodes begun in this environment + environment index) mod n_agents``: it moves
  to the next agent at every episode, and one batch covers the whole team. Episode starts
  come from an ``InitTracker`` added to the environments.
- Labels accumulate (R2BC: "the resulting per-agent demonstrations are accumulated"): each
  batch's expert-labelled (o_i, a_expert) pairs join one dataset, the last
  ``r2bc.dataset_labels`` of them kept (``conf/r2bc/default.yaml``), which replaces
  BenchMARL's replay buffer under IPPO and ISAC alike. The labels are stored in items of
  ``n_agents`` labels each (the shared, decentralised actor reads each agent's
  observation alone, so labels of different agents and steps can share an item).
- Behaviour cloning: loss ``-mean log pi_learner(a_expert | o)`` over minibatches drawn
  uniformly from the dataset (BenchMARL's number of updates per batch and minibatch size,
  in items), with the distribution the algorithm's actor uses (categorical for POGEMA,
  tanh-normal for VMAS). ``label_age``: how many iterations ago a minibatch's labels
  were collected, on average.
- Evaluation uses the learner alone (deterministic actions, required).

Logged under ``train/<group>/r2bc/``: the share of the expert-labelled samples so far from
each agent index (it cycles), the learner's agreement with the expert on each new
batch before training on it (discrete: share of equal actions; continuous: mean distance),
and the dataset's size in labels; ``train/<group>/label_age`` per update.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Iterable, Tuple

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase
from torchrl.data import LazyMemmapStorage, LazyTensorStorage, RandomSampler, ReplayBuffer, TensorDictReplayBuffer
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, exploration_type, set_exploration_type
from torchrl.objectives import LossModule


from benchmarl_mates.algorithms.common import model_lr
from benchmarl_mates.algorithms.learning_rates import param_group, Rate
from benchmarl_mates.algorithms.classes import algorithm_classes
from benchmarl_mates.algorithms.variants import MatesIppo, MatesIppoConfig, MatesIsac, MatesIsacConfig
from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.checkpoints import copy_tensors, network_state
from benchmarl_mates.models.roles import apply_roles, FROZEN
from benchmarl_mates.models.solo_network import model_config_from_dict
from benchmarl_mates.option_checks import check_options, settings_from
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import profile_of

INIT_KEY = "r2bc_episode_start"
EXPERT_KEY = "r2bc_expert"  # (group, EXPERT_KEY): True where the expert acted
ITERATION_KEY = "r2bc_iteration"  # (group, ITERATION_KEY): the iteration a label was collected in


@dataclass
class R2bcSettings:
    """``r2bc.*`` (``conf/r2bc/default.yaml`` says what each is)."""

    dataset_labels: int = 1_000_000

    def check(self, node: str) -> None:
        check_options(node, vars(self), {"dataset_labels": "count"})


def labelled_items(batch: TensorDictBase, group: str, n_agents: int, iteration: int) -> TensorDictBase:
    """The expert-labelled (o_i, a_expert) of a collected ``batch``, ``n_agents`` to an item:
    ``(items, n_agents, ...)``, every label marked; the remainder (< n_agents labels) dropped."""
    mask = batch.get((group, EXPERT_KEY)).squeeze(-1)
    observation = batch.get((group, "observation"))[mask]
    action = batch.get((group, "action"))[mask]
    items = observation.shape[0] // n_agents
    shape = (items, n_agents)
    return TensorDict(
        {
            group: TensorDict(
                {
                    "observation": observation[: items * n_agents].reshape(*shape, *observation.shape[1:]),
                    "action": action[: items * n_agents].reshape(*shape, *action.shape[1:]),
                    EXPERT_KEY: torch.ones(*shape, 1, dtype=torch.bool, device=mask.device),
                    ITERATION_KEY: torch.full((*shape, 1), iteration, device=mask.device),
                },
                batch_size=shape,
            )
        },
        batch_size=[items],
    )


class RoundRobinPolicy(TensorDictModuleBase):
    """Learner for every agent, the expert for one agent per episode (collection only)."""

    def __init__(self, learner: TensorDictModule, expert: TensorDictModule, group: str, n_agents: int):
        super().__init__()
        self.learner, self.expert, self.group, self.n_agents = learner, expert, group, n_agents
        self.in_keys = list(dict.fromkeys([*learner.in_keys, INIT_KEY]))
        self.out_keys = [*learner.out_keys, (group, EXPERT_KEY)]
        self.episodes = None  # episodes begun per environment

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = self.learner(tensordict)
        if exploration_type() == ExplorationType.DETERMINISTIC:  # evaluation: the learner
            return tensordict
        starts = tensordict.get(INIT_KEY).reshape(tensordict.batch_size).long()
        if self.episodes is None or self.episodes.shape != starts.shape or self.episodes.device != starts.device:
            self.episodes = torch.zeros_like(starts) - 1  # a count, not state: begun anew where the policy moved
        self.episodes = self.episodes + starts
        envs = torch.arange(starts.numel(), device=starts.device).reshape(starts.shape)
        controlled = (self.episodes + envs) % self.n_agents
        mask = controlled.unsqueeze(-1) == torch.arange(self.n_agents, device=starts.device)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            expert_action = self.expert(tensordict.select(*self.expert.in_keys).clone())[self.group, "action"]
        action = tensordict[self.group, "action"]
        wide = mask.reshape(*mask.shape, *([1] * (action.dim() - mask.dim())))
        tensordict.set((self.group, "action"), torch.where(wide, expert_action, action))
        tensordict.set((self.group, EXPERT_KEY), mask.unsqueeze(-1))
        return tensordict


class BehaviourCloningLoss(LossModule):
    """``loss_bc = -mean log pi(a_expert | o)`` over the expert-labelled samples;
    ``label_age``: the current iteration minus the labels' (``iteration()``)."""

    def __init__(self, actor: TensorDictModule, group: str, iteration):
        super().__init__()
        self.actor, self.group, self.iteration = actor, group, iteration

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        mask = tensordict.get((self.group, EXPERT_KEY)).squeeze(-1)
        dist = self.actor.get_dist(tensordict.select(*self.actor.in_keys).clone())
        log_prob = dist.log_prob(tensordict.get((self.group, "action")))
        loss = -(log_prob * mask).sum() / mask.sum().clamp_min(1)
        age = self.iteration() - tensordict.get((self.group, ITERATION_KEY)).float().mean()
        return TensorDict({"loss_bc": loss, "label_age": age.detach()}, [])


class R2bc:
    """Mixin before a MATES algorithm (``class R2bcIppo(R2bc, MatesIppo)``)."""

    def __init__(self, expert: Dict[str, Any], r2bc: Dict[str, Any], **kwargs):
        self.r2bc_settings = settings_from("r2bc", R2bcSettings, r2bc)
        del expert  # the settings node the prerequisite step read
        super().__init__(**kwargs)
        self.expert_checkpoint = self.prerequisites["expert"]  # the prerequisite step's
        self.expert_policies: Dict[str, TensorDictModule] = {}
        self.expert_counts: Dict[str, torch.Tensor] = {}

    def expert_policy(self, group: str) -> TensorDictModule:
        """The frozen expert actor of ``group`` (built once, from the expert checkpoint)."""
        if group not in self.expert_policies:
            network = model_config_from_dict(profile_of(task_name(self.experiment.task)).solo_network())
            expert = self._get_policy_for_loss(group, network, self.experiment.continuous_actions)
            copy_tensors(
                expert.named_parameters(),
                network_state(self.expert_checkpoint, group, "actor"),
                where=f"the expert actor in {self.expert_checkpoint}",
            )
            apply_roles(expert, {name: FROZEN for name, _ in expert.named_parameters()})
            self.expert_policies[group] = expert
        return self.expert_policies[group]

    def _get_loss(self, group: str, policy_for_loss: TensorDictModule, continuous: bool) -> Tuple[LossModule, bool]:
        return BehaviourCloningLoss(policy_for_loss, group, lambda: self.experiment.n_iters_performed), False

    def get_replay_buffer(self, group: str, transforms=None) -> ReplayBuffer:
        """The BC dataset: the last ``r2bc.dataset_labels`` labels (``n_agents`` to an item),
        sampled uniformly in minibatches of BenchMARL's size."""
        n_agents = len(self.group_map[group])
        # the storage is allocated whole at the first write: no larger than the run's labels
        # (one per collected frame)
        labels = min(self.r2bc_settings.dataset_labels, self.experiment_config.get_max_n_frames(self.on_policy))
        size = max(1, labels // n_agents)
        # an accumulating dataset, so BenchMARL's rule for replay buffers: experiment.buffer_device
        # (disk: memory-mapped files in the run's folder), whatever the algorithm's on-policy flag
        if self.buffer_device == "disk":
            storage = LazyMemmapStorage(size, device=self.device, scratch_dir=self.experiment.folder_name / f"labels_{group}")
        else:
            storage = LazyTensorStorage(size, device=self.buffer_device)
        return TensorDictReplayBuffer(
            storage=storage,
            sampler=RandomSampler(),
            batch_size=self.experiment_config.train_minibatch_size(self.on_policy),
        )

    def _get_parameters(self, group: str, loss: LossModule) -> Dict[str, Iterable]:
        report_parameters(group, loss)
        expert = sum(p.numel() for p in self.expert_policy(group).parameters())
        print(f"[benchmarl-mates] {group}: R2BC expert (frozen): {expert:,} from {self.expert_checkpoint}", flush=True)
        rate = Rate("model.lr", model_lr(self.model_config))
        return {"loss_bc": [param_group(loss.actor.parameters(), rate, self.experiment_config.lr)]}

    def _get_policy_for_collection(self, policy_for_loss: TensorDictModule, group: str, continuous: bool) -> TensorDictModule:
        return RoundRobinPolicy(policy_for_loss, self.expert_policy(group), group, len(self.group_map[group]))

    def process_env_fun(self, env_fun):
        env_fun = super().process_env_fun(env_fun)
        return lambda: TransformedEnv(env_fun(), InitTracker(init_key=INIT_KEY))

    def process_batch(self, group: str, batch: TensorDictBase) -> TensorDictBase:
        mask = batch.get((group, EXPERT_KEY)).squeeze(-1)
        counts = mask.reshape(-1, mask.shape[-1]).sum(0).float()
        self.expert_counts[group] = self.expert_counts.get(group, 0) + counts
        share = self.expert_counts[group] / self.expert_counts[group].sum()
        logs = {f"expert_share_agent_{i}": value for i, value in enumerate(share.tolist())}  # one host sync
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            learner = self.get_policy_for_loss(group)
            guess = learner(batch.select(*learner.in_keys).clone())[group, "action"]
        labels = batch[group, "action"]
        if self.experiment.continuous_actions:
            logs["action_distance"] = (guess - labels).norm(dim=-1)[mask].mean().item()
        else:
            logs["agreement"] = (guess == labels)[mask].float().mean().item()
        items = labelled_items(batch, group, len(self.group_map[group]), self.experiment.n_iters_performed)
        logs["dataset_labels"] = (len(self.experiment.replay_buffers[group]) + items.shape[0]) * len(self.group_map[group])
        self.experiment.logger.log(
            {f"train/{group}/r2bc/{k}": v for k, v in logs.items()}, step=self.experiment.n_iters_performed
        )
        return items

    def process_loss_vals(self, group: str, loss_vals: TensorDictBase) -> TensorDictBase:
        return loss_vals


R2bcIppo, R2bcIppoConfig = algorithm_classes(
    "R2bcIppo", (R2bc, MatesIppo), MatesIppoConfig, __name__,
    "R2BC whose expert is Classic MARL trained with IPPO (IPPO's collection settings).", nodes=("expert", "r2bc"))
R2bcIsac, R2bcIsacConfig = algorithm_classes(
    "R2bcIsac", (R2bc, MatesIsac), MatesIsacConfig, __name__,
    "R2BC whose expert is Classic MARL trained with ISAC (ISAC's replay settings).", nodes=("expert", "r2bc"))
