"""The critic warm-up (:class:`CriticWarmup`): for the first ``algorithm.critic_warmup_frames``
multi-agent frames only the critic side trains.

Where the actor starts as a competent frozen solo policy but the critic does not know the
multi-agent task (ISAC's solo Q-networks have never seen a team; MAPPO's, MASAC's and
MADDPG's centralised critics start at random), the first updates would push the adapter
along a critic that knows nothing. With ``critic_warmup_frames=N`` (default 0: off) the
first N / (frames collected per batch) batches drop the actor's loss (and SAC's temperature's)
before BenchMARL's optimizer loop, so the actor and its adapter stay as they are while the
critic (its adapters and head, or the centralised critic) learns the team's values.
"""
from __future__ import annotations

from tensordict import TensorDictBase



class CriticWarmup:
    """Behaviour: ``critic_warmup_frames`` (a field of the algorithm's config, default 0)."""

    config_fields = (("critic_warmup_frames", int, 0, "frames", False),)

    def __init__(self, critic_warmup_frames: int, **kwargs):
        super().__init__(**kwargs)
        self.critic_warmup_frames = critic_warmup_frames

    def process_loss_vals(self, group: str, loss_vals: TensorDictBase) -> TensorDictBase:
        loss_vals = super().process_loss_vals(group, loss_vals)
        # counted in batches, not collected frames: a collector may round its batch up (VMAS
        # collected 402 frames for a batch of 400); the option check makes N whole batches
        experiment = self.experiment
        batch = experiment.config.collected_frames_per_batch(experiment.on_policy)
        if experiment.n_iters_performed < self.critic_warmup_frames // batch:
            # SAC's temperature loss is held with the actor (it follows the actor's entropy)
            temperature = self.description.temperature
            return loss_vals.exclude(self.description.actor_loss, *((temperature.loss,) if temperature else ()))
        return loss_vals
