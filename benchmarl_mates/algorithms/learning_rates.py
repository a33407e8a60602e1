"""Which learning rate each trainable group of a MATES algorithm takes, named by the
setting that sets it.

BenchMARL makes one Adam per loss at ``experiment.lr``. MATES' algorithms give each Adam
param groups of the trainable tensors only, each group with the rate of the setting that
names it (``None`` there: ``experiment.lr``):

- the policy (actor adapter; a Q-value policy's adapter): ``model.lr``;
- the critic (its adapters and value head; a centralised critic, from scratch): ``critic_model.lr``
  (by default the actor's ``model.lr``, as ``conf`` composes it);
- SAC's entropy temperature: ``algorithm.alpha_lr`` (:class:`TemperatureRate`);
- QMIX's mixer, trained by the policy's loss: ``algorithm.mixer_lr`` (:class:`MixerRate`).

Each param group carries its ``setting`` (a key Adam keeps and ignores), which the set-up
line prints with the rate and the count.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional

import torch


#: the setting of a loss BenchMARL optimises that no other setting names
EXPERIMENT_LR = "experiment.lr"


@dataclass(frozen=True)
class Rate:
    """A learning rate and the setting it comes from (``lr=None``: ``experiment.lr``)."""

    setting: str
    lr: Optional[float]


def param_group(params: Iterable[torch.Tensor], rate: Rate, default_lr: float) -> Dict:
    """One Adam param group of the trainable ``params`` at ``rate`` (``default_lr`` if unset)."""
    return {"params": [p for p in params if p.requires_grad], "lr": rate.lr if rate.lr is not None else default_lr,
            "setting": rate.setting if rate.lr is not None or rate.setting == EXPERIMENT_LR
            else f"{rate.setting} unset: {EXPERIMENT_LR}"}


def describe(group: str, optimizers: Dict[str, List[Dict]]) -> str:
    """The set-up line: each optimizer's param groups with their count, rate and setting."""
    parts = [f"{loss}: " + ", ".join(f"{sum(p.numel() for p in g['params']):,} at {g['lr']:g} ({g['setting']})"
                                     for g in groups)
             for loss, groups in optimizers.items()]
    return f"[benchmarl-mates] {group} optimizers: " + ("; ".join(parts) if parts else "none (nothing trains)")


class TemperatureRate:
    """Behaviour of MATES' SAC algorithms: SAC's temperature at ``algorithm.alpha_lr``."""

    config_fields = (("alpha_lr", Optional[float], None, "positive", True),)

    def __init__(self, alpha_lr: Optional[float], **kwargs):
        super().__init__(**kwargs)
        self.alpha_lr = alpha_lr

    def learning_rates(self, loss) -> Dict[str, List]:
        return {**super().learning_rates(loss),
                self.description.temperature.loss: [(Rate("algorithm.alpha_lr", self.alpha_lr), None)]}


class MixerRate:
    """Behaviour of MATES' QMIX: the mixer, which BenchMARL trains with the policy's loss,
    in a param group of its own at ``algorithm.mixer_lr``."""

    config_fields = (("mixer_lr", Optional[float], None, "positive", True),)

    def __init__(self, mixer_lr: Optional[float], **kwargs):
        super().__init__(**kwargs)
        self.mixer_lr = mixer_lr

    def learning_rates(self, loss) -> Dict[str, List]:
        rates = super().learning_rates(loss)
        policy = {id(p) for p in getattr(loss, self.description.policy.params).values(True, True)}
        (policy_rate, _), = rates[self.description.actor_loss]
        rates[self.description.actor_loss] = [(policy_rate, policy), (Rate("algorithm.mixer_lr", self.mixer_lr), None)]
        return rates
