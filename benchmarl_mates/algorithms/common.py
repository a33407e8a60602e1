"""What MATES' algorithms add to BenchMARL's, whatever the loss: the solo weights written
where the loss reads them, roles applied, and only trainable tensors in the optimizers.

Prepared before the algorithm is built, by the prerequisite step its config runs
(``prerequisites/step.py``): the models' solo networks, checkpoints and solo view (new model
configs on the experiment), the task's callbacks, and what the constructor is handed as
``prepared`` (:class:`Prepared`: the checkpoints the run built on, PegMARL's
demonstrations). The constructor runs nothing.

Frozen: once each loss is built, the solo weights are written into its copies
(``algorithms/solo_weights.py``) and ``apply_roles`` sets every parameter's
``requires_grad`` from the role its model declares (``models/roles.py``), ISAC's expanded
Q-slots included.
A policy with nothing to train makes its loss train nothing: its critic (or mixer) and
SAC's temperature serve only the policy's updates.
Optimizers: BenchMARL hands every loss parameter to Adam, frozen ones included; these
algorithms hand over only those with ``requires_grad``, each group at the rate of the
setting that names it (``algorithms/learning_rates.py``), printed at set-up.

What differs between BenchMARL's algorithms is said once per algorithm, in its
:class:`~benchmarl_mates.losses.LossDescription` (``losses.py``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Set, Tuple

from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.algorithms.learning_rates import describe, EXPERIMENT_LR, param_group, Rate
from benchmarl_mates.algorithms.solo_weights import write_solo_weights
from benchmarl_mates.losses import LossDescription
from benchmarl_mates.models.roles import apply_roles, loss_roles


def model_lr(model_config) -> Optional[float]:
    """The model config's own learning rate (this package's models have one), else ``None``."""
    return getattr(model_config, "lr", None)


@dataclass(frozen=True)
class Prepared:
    """What the prerequisite step hands the algorithm's constructor: ``checkpoints``,
    ``{kind: checkpoint path}`` the run built on (``solo``, ``expert``; its
    ``prerequisites.json`` holds their digests); ``demonstrations``: PegMARL's expert
    transitions (``{"observation", "action", "next_observation"}``, ``[n, ...]``), else ``None``."""

    checkpoints: Dict[str, str] = field(default_factory=dict)
    demonstrations: Optional[Any] = None


#: BenchMARL algorithm name -> its MATES config class (filled by ``algorithms/variants.py``)
MATES_CONFIGS: Dict[str, type] = {}


class MatesAlgorithm:
    """Mixin, before a BenchMARL algorithm in the bases (``algorithms/variants.py`` makes
    one class per algorithm with its :class:`~benchmarl_mates.losses.LossDescription`, its
    ``description``)."""

    description: LossDescription

    def __init__(self, solo: Dict, prepared: Prepared, **kwargs):
        super().__init__(**kwargs)
        self.prepared = prepared
        del solo  # the settings node the step read

    @property
    def prerequisites(self) -> Dict[str, str]:
        """``{kind: checkpoint}`` the run built on (its ``prerequisites.json``)."""
        return self.prepared.checkpoints

    def _get_loss(self, group: str, policy_for_loss, continuous: bool):
        loss, use_target = super()._get_loss(group, policy_for_loss, continuous)
        apply_roles(loss, loss_roles(loss))
        if not any(p.requires_grad for p in getattr(loss, self.description.policy.params).values(True, True)):
            loss.requires_grad_(False)  # nothing of the policy trains (Solo, Random policy)
        write_solo_weights(loss, self.description)
        # nothing to train keeps target == online: no target updater
        return loss, use_target and any(p.requires_grad for p in loss.parameters())

    def learning_rates(self, loss) -> Dict[str, List[Tuple[Rate, Optional[Set[int]]]]]:
        """``{loss name: [(rate, ids of the parameters it takes, or None: the rest)]}``
        (``algorithms/learning_rates.py``); a loss not named here trains at ``experiment.lr``."""
        rates = {self.description.actor_loss: [(Rate("model.lr", model_lr(self.model_config)), None)]}
        if self.description.critic_loss is not None:
            rates[self.description.critic_loss] = [(Rate("critic_model.lr", model_lr(self.critic_model_config)), None)]
        return rates

    def _get_parameters(self, group: str, loss) -> Dict[str, List[Dict]]:
        """BenchMARL's ``{loss name: parameters}`` -> ``{loss name: Adam param groups}`` of
        the trainable tensors at their rates; a loss with nothing to train (the Solo
        baseline's) gets no optimizer, which BenchMARL's update loop allows."""
        parameters = super()._get_parameters(group, loss)
        report_parameters(group, loss)
        rates = self.learning_rates(loss)
        optimizers = {}
        for name, params in parameters.items():
            trainable, taken, groups = [p for p in params if p.requires_grad], set(), []
            for rate, ids in rates.get(name, [(Rate(EXPERIMENT_LR, None), None)]):
                chosen = [p for p in trainable if id(p) not in taken and (ids is None or id(p) in ids)]
                taken.update(id(p) for p in chosen)
                if chosen:
                    groups.append(param_group(chosen, rate, self.experiment_config.lr))
            if groups:
                optimizers[name] = groups
        return optimizers

    def get_parameters(self, group: str) -> Dict[str, List[Dict]]:
        optimizers = super().get_parameters(group)
        print(describe(group, optimizers), flush=True)
        return optimizers
