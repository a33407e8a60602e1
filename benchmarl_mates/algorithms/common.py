"""What MATES' algorithms add to BenchMARL's, whatever the loss: models prepared before they
are built, and only trainable tensors in the optimizers.

Prepared (when the algorithm is built, before any model): every model config that holds
the solo network (:class:`~benchmarl_mates.models.roles.SoloBackedConfig`) gets the task's
solo network as ``backbone`` if it has none, and the solo checkpoint if it loads one and
has none: ``solo.checkpoint`` if given, else the solo phase's (trained now or reused from
the cache). The random state is restored afterwards, so the models are initialised the
same whether the solo phase trained or came from the cache. The task's metric callbacks
are attached (``benchmarl.run`` passes none).

Frozen: once each loss is built, ``apply_roles`` sets every parameter's ``requires_grad``
from the role its model declares (``models/roles.py``), ISAC's expanded Q-slots included.
A policy with nothing to train makes its loss train nothing: its critic (or mixer) and
SAC's temperature serve only the policy's updates.
Optimizers: BenchMARL hands every loss parameter to Adam, frozen ones included; these
algorithms hand over only those with ``requires_grad``, each group at the rate of the
setting that names it (``algorithms/learning_rates.py``), printed at set-up.

What differs between BenchMARL's algorithms is said once per algorithm, in its
:class:`~benchmarl_mates.losses.LossDescription` (``losses.py``).
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Dict, List, Optional, Set, Tuple


from benchmarl.algorithms import algorithm_config_registry
from benchmarl.models import MlpConfig

from benchmarl_mates.accounting import report_parameters
from benchmarl_mates.algorithms.solo_weights import write_solo_weights
from benchmarl_mates.algorithms.learning_rates import describe, EXPERIMENT_LR, param_group, Rate
from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.losses import CENTRALISED_CRITIC, DESCRIPTIONS, LossDescription, NO_CRITIC
from benchmarl_mates.models.external_network import EXTERNAL
from benchmarl_mates.models.roles import apply_roles, loss_roles, SoloBackedConfig
from benchmarl_mates.option_checks import check_algorithm, check_experiment, check_option, settings_from, trained_frames
from benchmarl_mates.prerequisites.run import algorithm_fields, algorithm_name, spec_shapes
from benchmarl_mates.prerequisites.settings import preserved_random_state, resolve_checkpoint, RunSettings
from benchmarl_mates.prerequisites.solo import solo_phase
from benchmarl_mates.tasks.counterpart import check_counterpart
from benchmarl_mates.tasks.neighbours import check_mask_in_counterpart, neighbour_mask
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import check_algorithm_task, PROFILES, profile_of, SHIPPED_TASKS
from benchmarl_mates.tasks.solo_view import read_solo_view


#: in each experiment folder: the prerequisite checkpoints (solo, expert) the run used
PREREQUISITES_FILE = "prerequisites.json"


def model_lr(model_config) -> Optional[float]:
    """The model config's own learning rate (this package's models have one), else ``None``."""
    return getattr(model_config, "lr", None)


#: BenchMARL algorithm name -> its MATES config class (filled by ``algorithms/variants.py``)
MATES_CONFIGS: Dict[str, type] = {}


def check_restored_run(experiment) -> None:
    """Refuses ``experiment.restore_file`` unless it is a checkpoint of a run of this
    algorithm, task and model, before any prerequisite trains: BenchMARL loads it only at the
    end of the set-up, and names a restored run's folder ``<algorithm>_<task>_<model>__<id>``
    (``Experiment._setup_name``; its ``reload_from_file`` relies on the same layout)."""
    restore = experiment.config.restore_file
    if restore is None:
        return
    path = Path(restore).expanduser()
    if not path.is_file():
        raise FileNotFoundError(
            f"experiment.restore_file={restore}: no such file. Point it at a checkpoints/checkpoint_<frames>.pt "
            "of a run of this algorithm, task and model, or leave it unset to start a new run.")
    ours = f"{experiment.algorithm_name}_{experiment.task_name}_{experiment.model_name}"
    folder = path.resolve().parent.parent.name
    theirs = folder.split("__")[0] if "__" in folder else None
    if theirs is None:
        print(f"[benchmarl-mates] experiment.restore_file={restore}: its folder '{folder}' is not named as "
              "BenchMARL names runs, so which algorithm, task and model it ran cannot be checked before loading",
              flush=True)
    elif theirs != ours:
        raise ValueError(
            f"experiment.restore_file={restore} is a checkpoint of a '{theirs}' run (algorithm_task_model), "
            f"this run is '{ours}': its weights do not fit this run's networks. Restore it with the algorithm and "
            "model it was trained with (model=layers/mlp for Classic MARL), or leave experiment.restore_file unset.")


class MatesAlgorithm:
    """Mixin, before a BenchMARL algorithm in the bases (``algorithms/variants.py`` makes
    one class per algorithm with its :class:`~benchmarl_mates.losses.LossDescription`, its
    ``description``)."""

    description: LossDescription

    def __init__(self, solo: Dict, **kwargs):
        super().__init__(**kwargs)
        check_experiment(self.experiment_config)
        check_algorithm(self.experiment.algorithm_config)
        for prefix, config in (("model", self.model_config), ("critic_model", self.critic_model_config)):
            if hasattr(config, "num_cells"):  # BenchMARL's MLP as a centralised critic
                check_option(f"{prefix}.num_cells", config.num_cells, "widths", example="[256, 256]")
        check_restored_run(self.experiment)
        self.solo = settings_from("solo", RunSettings, solo)
        self.prerequisites: Dict[str, str] = {}
        trained_frames(self.experiment_config, self.on_policy)
        name = task_name(self.experiment.task)
        check_algorithm_task(algorithm_name(self.experiment.algorithm_config), name)
        if self.description.critic == NO_CRITIC and getattr(self.model_config, "train_head", False):
            print(f"[benchmarl-mates] model.train_head=true under {algorithm_name(self.experiment.algorithm_config)}: "
                  "the policy is the Q-network, so its last layer, the single-agent policy's own, trains: partial "
                  "fine-tuning of the solo policy, not MATES (whose solo policy stays frozen)", flush=True)
        self._prepare_models(name)
        if name in PROFILES:
            self._attach_callbacks(profile_of(name).callbacks())

    def _solo_backed(self) -> List[SoloBackedConfig]:
        configs = (self.model_config, self.critic_model_config)
        return [c for c in configs if isinstance(c, SoloBackedConfig)]

    def _use_external_networks(self) -> None:
        """``solo.policy`` (and ``solo.critic``): the solo networks are the user's own modules
        (``models/external_network.py``); without ``solo.critic`` a solo-backed critic is
        BenchMARL's MLP, trained from scratch, said at set-up."""
        actor, critic = self.model_config, self.critic_model_config
        if not isinstance(actor, SoloBackedConfig):
            raise ValueError(f"solo.policy={self.solo.policy}: the policy of this method ({type(actor).__name__}) "
                             "holds no solo network to take it; use a method that does (model=mates, mates_nh, solo, "
                             "solo_visible, finetune).")
        actor.backbone = {"name": EXTERNAL, "source": self.solo.policy, "setting": "solo.policy"}
        if isinstance(critic, SoloBackedConfig):
            if self.solo.critic:
                critic.backbone = {"name": EXTERNAL, "source": self.solo.critic, "setting": "solo.critic"}
                return
            self.critic_model_config = MlpConfig.get_from_yaml()
            print(f"[benchmarl-mates] solo.policy={self.solo.policy} came without a critic (solo.critic unset): the "
                  "critic is BenchMARL's MLP (layers/mlp), trained from scratch", flush=True)
        elif self.solo.critic:
            which = ("centralised, BenchMARL's own from scratch" if self.description.critic == CENTRALISED_CRITIC
                     else "none: the policy is the Q-network")
            raise ValueError(f"solo.critic={self.solo.critic}: under this algorithm the critic is {which}, so no "
                             "solo critic is read; drop solo.critic.")

    def _prepare_models(self, task: str) -> None:
        if self.solo.policy:
            self._use_external_networks()
        backed = self._solo_backed()
        for config in backed:
            if config.backbone is None:
                config.backbone = profile_of(task).solo_network()
        viewing = [c for c in backed if c.needs_solo_view() and c.solo_view is None]
        loading = [c for c in backed if c.needs_solo_checkpoint()]
        if (loading or viewing) and task in PROFILES:  # the solo phase and the solo view read it
            check_counterpart(self.experiment.task, self.group_map, self.observation_spec, self.action_spec,
                              self.experiment.continuous_actions)
            self._check_neighbours(task)
            print(f"[benchmarl-mates] {task}'s single-agent counterpart: one agent, the team's observation and "
                  "actions, N_i where the profile says (checked)", flush=True)
        if viewing:
            view = self.solo_view(task)
            for config in viewing:
                config.solo_view = view
        if loading:
            narrower = all(c.widens_solo_inputs() for c in loading)
            # a checkpoint set on a model config (model.checkpoint=...) is checked like solo.checkpoint
            for config in loading:
                if config.checkpoint is not None:
                    setting = "model.checkpoint" if config is self.model_config else "critic_model.checkpoint"
                    self.solo_checkpoint(task, narrower, given=config.checkpoint, given_as=setting)
            unset = [c for c in loading if c.checkpoint is None]
            if unset:
                checkpoint = self.solo_checkpoint(task, narrower)
                for config in unset:
                    config.checkpoint = checkpoint
                self.record_prerequisite("solo", checkpoint)

    def _check_neighbours(self, task: str) -> None:
        """The profile's N_i mask of each group's observation: a bool tensor of its shape,
        neither empty nor everything (``tasks/neighbours.py``; the solo view checks more)."""
        profile = profile_of(task)
        if profile.neighbours is None:
            return
        for group in self.group_map:
            if (group, "observation") in self.observation_spec.keys(True, True):
                shape = self.observation_spec[group, "observation"].shape[1:]
                where = f"{task} ({group}/observation)"
                mask = neighbour_mask(profile, self.experiment.task.config, shape, where)
                if task not in SHIPPED_TASKS:  # a plugin's mask, over whole counterpart episodes (the shipped are tested)
                    check_mask_in_counterpart(self.experiment.task, group, shape, mask, where,
                                              self.experiment.continuous_actions)

    def solo_view(self, task: str) -> Dict:
        """Where N_i is in the observation and what the task's single-agent counterpart
        shows there (``tasks/solo_view.py``), read once from the counterpart."""
        (group,) = self.group_map
        key = "observation"
        shape = self.observation_spec[group, key].shape[1:]
        with preserved_random_state():
            view = read_solo_view(self.experiment.task, group, key, shape, self.experiment.continuous_actions)
        return {"key": key, **view}

    def record_prerequisite(self, kind: str, checkpoint: str) -> None:
        """Writes ``{kind: checkpoint}`` (all so far) to ``<experiment folder>/prerequisites.json``
        (atomically): what ``benchmarl_mates.evaluate`` passes back as ``<kind>.checkpoint``."""
        self.prerequisites[kind] = str(Path(checkpoint).expanduser().resolve())
        path = Path(self.experiment.folder_name) / PREREQUISITES_FILE
        write_text_atomically(path, json.dumps(self.prerequisites, indent=1))

    def solo_checkpoint(self, task: str, narrower_observation: bool = False, given: Optional[str] = None,
                        given_as: Optional[str] = None) -> str:
        """``given`` (by the setting ``given_as``), else ``solo.checkpoint`` if set, else the
        solo phase's (trained now or reused), checked against this run
        (``prerequisites.settings.resolve_checkpoint``)."""
        settings = self.solo if given is None else dataclasses.replace(self.solo, checkpoint=given)
        phase = self._solo_phase(task) if not settings.checkpoint or task in PROFILES else None
        return resolve_checkpoint(
            "solo",
            settings,
            phase,
            given_as=given_as,
            groups=list(self.group_map),
            observation=spec_shapes(self.observation_spec),
            action=spec_shapes(self.action_spec),
            narrower_observation=narrower_observation,
            **self.solo_checks(),
        )

    def solo_checks(self) -> Dict:
        """What this algorithm's solo checkpoint must hold beyond its record and shapes
        (arguments of ``check_prerequisite_checkpoint``): the loss family of its solo
        algorithm, read from the checkpoint's own contents."""
        return {"family": DESCRIPTIONS[self.description.solo].family}

    def solo_networks(self, task: str) -> Tuple[Dict, Dict]:
        """The solo actor's and critic's model config dicts: the models' backbones, or the
        task's solo network for a model that holds none."""
        def network(config) -> Dict:
            if isinstance(config, SoloBackedConfig):
                return config.backbone
            return profile_of(task).solo_network()

        return network(self.model_config), network(self.critic_model_config)

    def _solo_phase(self, task: str):
        experiment = self.experiment
        actor, critic = self.solo_networks(task)
        return solo_phase(
            task_name=task,
            task_config=experiment.task.config,
            algorithm_config=self.plain_algorithm_config(),
            actor=actor,
            critic=critic,
            experiment_config=experiment.config,
            seed=experiment.seed,
            settings=self.solo,
        )

    def plain_algorithm_config(self, algorithm: Optional[str] = None):
        """This run's BenchMARL algorithm fields as the MATES config of ``algorithm``
        (default: the solo phase's, ``description.solo``), the fields that algorithm lacks at its
        yaml's values and the MATES-only ones at their defaults (e.g. no critic warm-up):
        what the prerequisite runs train with."""
        name = algorithm or self.description.solo
        base = algorithm_config_registry[name]
        fields = algorithm_fields(self.experiment.algorithm_config)
        values = {f.name: fields[f.name] if f.name in fields else getattr(base.get_from_yaml(), f.name)
                  for f in dataclasses.fields(base)}
        return MATES_CONFIGS[name](**values, solo={})

    def _attach_callbacks(self, callbacks) -> None:
        present = {type(c) for c in self.experiment.callbacks}
        for callback in callbacks:
            if type(callback) not in present:
                callback.experiment = self.experiment
                self.experiment.callbacks = [*self.experiment.callbacks, callback]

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
