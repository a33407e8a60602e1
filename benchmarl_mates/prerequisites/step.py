"""The prerequisite step: what a MATES run needs before its algorithm is built, run once per
experiment by the algorithm config's ``get_algorithm`` (``algorithms/classes.py``), which is
BenchMARL's one call that sees the built task and every config before any model.

In order, before anything trains: the options (experiment, algorithm, the behaviours'
fields, the settings nodes), a restored run's checkpoint, the algorithm against the task.
Then every model config that holds the solo network
(:class:`~benchmarl_mates.models.roles.SoloBackedConfig`) is built again as a new config
(the composed one is never edited; the experiment gets the new ones) with the task's solo
network as ``backbone`` if it has none (``solo.policy``/``solo.critic``: the user's own module), the
solo view if it masks N_i, and the solo checkpoint if it loads one and has none:
``solo.checkpoint`` if given, else the solo phase's (trained now or reused from the cache),
checked against this run. The random state is restored afterwards, so the models are
initialised the same whether the solo phase trained or came from the cache. The
expert-guided baselines' own inputs follow (PegMARL's demonstrations; R2BC's expert). Every
input the run built on (the checkpoints, an outside network) is written with its digest to
``<experiment folder>/prerequisites.json`` (``prerequisites/record.py``); the checkpoints'
paths and the demonstrations are handed to the algorithm's constructor
(:class:`~benchmarl_mates.algorithms.common.Prepared`); the task's metric callbacks are
attached, and the check of the run folder's room (``prerequisites/room.py``).
"""
from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

from hydra.core.hydra_config import HydraConfig

from benchmarl.algorithms import algorithm_config_registry

from benchmarl_mates.algorithms.common import MATES_CONFIGS, MatesAlgorithm, Prepared
from benchmarl_mates.algorithms.option_scope import check_scopes, RunFacts
from benchmarl_mates.algorithms.pegmarl import PegMarl, PegMarlSettings
from benchmarl_mates.algorithms.r2bc import R2bc, R2bcSettings
from benchmarl_mates.algorithms.task_fit import check_algorithm_task
from benchmarl_mates.losses import CENTRALISED_CRITIC, DESCRIPTIONS, SOLO_CRITIC
from benchmarl_mates.models.critic_mlp import CriticMlpConfig
from benchmarl_mates.models.external_network import EXTERNAL
from benchmarl_mates.models.mates import MatesFields
from benchmarl_mates.models.roles import SoloBackedConfig
from benchmarl_mates.option_checks import check_algorithm, check_experiment, check_option, settings_from, trained_frames
from benchmarl_mates.digests import ChangedInputError, file_record
from benchmarl_mates.prerequisites.demonstrations import Demonstrations
from benchmarl_mates.prerequisites.room import RunFolderRoom
from benchmarl_mates.prerequisites.record import (
    checkpoint_record, outside_network_record, PLAN_FILE, PLAN_RECORD, PREREQUISITES_FILE, read_prerequisites,
    write_prerequisites,
)
from benchmarl_mates.prerequisites.run import (
    algorithm_fields, algorithm_name, building_a_prerequisite, check_run_configs, PrerequisiteRun, read_record,
    spec_shapes,
)
from benchmarl_mates.prerequisites.settings import (
    configured_run, preserved_random_state, resolve_checkpoint, RunSettings, with_overrides,
)
from benchmarl_mates.prerequisites.solo import solo_phase
from benchmarl_mates.tasks.counterpart import check_counterpart
from benchmarl_mates.tasks.neighbours import (
    check_mask_in_counterpart, check_team_episodes, counterpart_envs, neighbour_mask, team_of_one,
)
from benchmarl_mates.tasks.profile import task_name
from benchmarl_mates.tasks.registry import PROFILES, profile_of, SHIPPED_TASKS
from benchmarl_mates.tasks.solo_view import read_solo_view



def check_restore_file(restore: str) -> Path:
    """``experiment.restore_file`` as a path, refused where there is no such file."""
    path = Path(restore).expanduser()
    if not path.is_file():
        raise FileNotFoundError(
            f"experiment.restore_file={restore}: no such file. Point it at a checkpoints/checkpoint_<frames>.pt "
            "of a run of this algorithm, task and model, or leave it unset to start a new run.")
    return path


def check_restored_run(experiment) -> None:
    """Refuses ``experiment.restore_file`` unless it is a checkpoint of a run of this
    algorithm, task and model, before any prerequisite trains: BenchMARL loads it only at the
    end of the set-up, and names a restored run's folder ``<algorithm>_<task>_<model>__<id>``
    (``Experiment._setup_name``; its ``reload_from_file`` relies on the same layout)."""
    restore = experiment.config.restore_file
    if restore is None:
        return
    path = check_restore_file(restore)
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


def plain_algorithm_config(config, algorithm: str):
    """This run's BenchMARL algorithm fields (of its algorithm config ``config``) as the MATES
    config of ``algorithm``, the fields that algorithm lacks at its yaml's values and the
    MATES-only ones at their defaults (e.g. no critic warm-up): what the prerequisite runs
    train with."""
    base = algorithm_config_registry[algorithm]
    fields = algorithm_fields(config)
    values = {f.name: fields[f.name] if f.name in fields else getattr(base.get_from_yaml(), f.name)
              for f in dataclasses.fields(base)}
    return MATES_CONFIGS[algorithm](**values, solo={})


class PrerequisiteStep:
    """The step of a MATES algorithm config (see the module docstring); ``run()`` does it."""

    #: whether the step reads the solo phase beyond the models' solo networks (PegMARL's demonstrations)
    reads_solo_phase = False

    def __init__(self, config, experiment):
        self.config, self.experiment = config, experiment
        self.algorithm = config.associated_class()
        self.description = self.algorithm.description
        self.prerequisites: Dict[str, str] = {}
        self.records: Dict[str, Dict] = {}
        self.demonstrations = None
        #: the actor's and the critic's configs as the run builds them: replaced, never edited
        self.actor, self.critic = experiment.model_config, experiment.critic_model_config

    def replace_model(self, config, **changes):
        """``config`` (the actor's or the critic's, or both) replaced by a new config with
        ``changes`` (and the role BenchMARL's ``Experiment`` gave it, which is no field);
        returns it."""
        new = dataclasses.replace(config, **changes)
        new.is_critic = config.is_critic
        if config is self.actor:
            self.actor = new
        if config is self.critic:
            self.critic = new
        return new

    def run(self) -> Prepared:
        """The step; returns what the algorithm's constructor is handed."""
        self.check_options()
        if self.solo_backed():  # a team of one: allowed (MATES on the counterpart itself), said
            for group, agents in self.experiment.group_map.items():
                line = team_of_one(len(agents))
                if line:
                    print(f"[benchmarl-mates] group '{group}' has one agent: {line}", flush=True)
        name = task_name(self.experiment.task)
        check_algorithm_task(algorithm_name(self.config), name)
        if name in PROFILES and name not in SHIPPED_TASKS:  # the shipped tasks are tested
            self.check_plugin(name)
        self.prepare_models(name)
        self.prepare_own(name)
        self.experiment.model_config, self.experiment.critic_model_config = self.actor, self.critic
        if not building_a_prerequisite():  # the job's run (a prerequisite's own is the cache's to check and keep)
            self.record_plan()
            self.copy_hydra_record()
            self.attach_callbacks([RunFolderRoom()])
        if name in PROFILES:
            self.attach_callbacks(profile_of(name).callbacks())
        return Prepared(dict(self.prerequisites), self.demonstrations)

    def check_options(self) -> None:
        for line in self.check_settings():
            print(f"[benchmarl-mates] {line}", flush=True)
        check_restored_run(self.experiment)

    def check_settings(self) -> List[str]:
        """The run's options, on its configs alone (the plan runs this too, before the job):
        the experiment's, the algorithm's, the behaviours' fields, the critic's widths, the
        settings nodes, the frames, the option scopes; the lines to say, or ``ValueError``."""
        experiment = self.experiment
        check_experiment(experiment.config)
        check_algorithm(self.config)
        for base in self.algorithm.__mro__:  # the behaviours' own fields
            for field_name, _, _, rule, optional in vars(base).get("config_fields", ()):
                check_option(f"algorithm.{field_name}", getattr(self.config, field_name), rule, optional=optional)
        for prefix, config in (("model", self.actor), ("critic_model", self.critic)):
            if hasattr(config, "num_cells"):  # BenchMARL's MLP as a centralised critic
                check_option(f"{prefix}.num_cells", config.num_cells, "widths", example="[256, 256]")
        self.solo = settings_from("solo", RunSettings, self.config.solo)
        critic = self.critic
        if (self.solo.policy and not self.solo.critic and isinstance(critic, MatesFields) and not critic.random_backbone
                and not critic.train_head and self.description.critic == SOLO_CRITIC):
            raise ValueError(f"solo.policy={self.solo.policy} without solo.critic: the critic is BenchMARL's MLP "
                             "from scratch, so MATES-NH (the solo critic with its value head frozen) would be MATES. "
                             "Give the policy's critic (solo.critic=...), or use model=mates.")
        trained_frames(experiment.config, self.config.on_policy())
        self.check_prerequisite_settings("solo", self.solo, self.description.solo)
        return check_scopes(RunFacts(algorithm_name(self.config), self.description, self.config, experiment,
                                     reads_solo=bool(self.solo_backed()) or self.reads_solo_phase))

    def check_prerequisite_settings(self, kind: str, settings: RunSettings, algorithm: str) -> None:
        """A prerequisite run's own settings (``<kind>.experiment.*``, ``<kind>.algorithm.*``,
        ``<kind>.select``) as it would train with them, checked as it checks them
        (``run.check_run_configs``), without building it."""
        check_run_configs(kind, settings.select,
                          with_overrides(plain_algorithm_config(self.config, algorithm), settings.algorithm,
                                         f"{kind}.algorithm"),
                          with_overrides(self.experiment.config, settings.experiment, f"{kind}.experiment"))

    def prepare_own(self, task: str) -> None:
        """What a baseline needs beyond the solo network (none here)."""

    def solo_backed(self) -> List[SoloBackedConfig]:
        return [c for c in (self.actor, self.critic) if isinstance(c, SoloBackedConfig)]

    def use_external_networks(self) -> None:
        """``solo.policy`` (and ``solo.critic``): the solo networks are the user's own modules
        (``models/external_network.py``); without ``solo.critic`` a solo-backed critic is
        BenchMARL's MLP, trained from scratch, said at set-up."""
        actor, critic = self.actor, self.critic
        if not isinstance(actor, SoloBackedConfig):
            raise ValueError(f"solo.policy={self.solo.policy}: the policy of this method ({type(actor).__name__}) "
                             "holds no solo network to take it; use a method that does (model=mates, mates_nh, solo, "
                             "solo_visible, finetune).")
        self.replace_model(actor, backbone=self.outside_network("solo.policy", self.solo.policy))
        if isinstance(critic, SoloBackedConfig):
            if self.solo.critic:
                self.replace_model(self.critic, backbone=self.outside_network("solo.critic", self.solo.critic))
                return
            # BenchMARL's MLP, at the learning rate the critic was given (critic_model.lr)
            self.critic = dataclasses.replace(CriticMlpConfig.get_from_yaml(), lr=critic.lr)
            self.critic.is_critic = critic.is_critic
            print(f"[benchmarl-mates] solo.policy={self.solo.policy} came without a critic (solo.critic unset): the "
                  "critic is BenchMARL's MLP (layers/mlp), trained from scratch at critic_model.lr="
                  f"{'experiment.lr' if critic.lr is None else critic.lr}", flush=True)
        elif self.solo.critic:
            which = ("centralised, BenchMARL's own from scratch" if self.description.critic == CENTRALISED_CRITIC
                     else "none: the policy is the Q-network")
            raise ValueError(f"solo.critic={self.solo.critic}: under this algorithm the critic is {which}, so no "
                             "solo critic is read; drop solo.critic.")

    def outside_network(self, setting: str, source: str) -> Dict[str, str]:
        """The backbone of an outside network (a file by its absolute path), recorded."""
        record = outside_network_record(source, setting)
        self.write_record(setting, record)
        return {"name": EXTERNAL, "source": record["source"], "setting": setting}

    def prepare_models(self, task: str) -> None:
        if self.solo.policy:
            self.use_external_networks()
        slots = self.description.critic_network.slots if self.description.critic_network else None
        if slots is not None and isinstance(self.critic, SoloBackedConfig) and self.critic.q_slot is None:
            self.replace_model(self.critic, q_slot=0)  # built from solo Q-network 0; the loss's fill writes every slot
        for config in self.solo_backed():
            if config.backbone is None:
                self.replace_model(config, backbone=profile_of(task).solo_network())
        backed, critic = self.solo_backed(), self.critic
        if (slots is not None and isinstance(critic, SoloBackedConfig) and critic.backbone.get("name") == EXTERNAL
                and not hasattr(critic.associated_class(), "new_adapter")):  # MATES' slots get adapters of their own
            print(f"[benchmarl-mates] {critic.backbone['setting']}={critic.backbone['source']} is one Q-network: "
                  f"each of SAC's {getattr(self.config, slots)} Q-slots starts as it, and with no adapter of their own "
                  "they stay alike (the min over them is one network's value)", flush=True)
        viewing = [c for c in backed if c.needs_solo_view() and c.solo_view is None]
        loading = [c for c in backed if c.needs_solo_checkpoint()]
        if (loading or viewing) and task in PROFILES:  # the solo phase and the solo view read it
            experiment = self.experiment
            check_counterpart(experiment.task, experiment.group_map, experiment.observation_spec,
                              experiment.action_spec, experiment.continuous_actions)
            self.check_neighbours(task)
            print(f"[benchmarl-mates] {task}'s single-agent counterpart: one agent, the team's observation and "
                  "actions, N_i where the profile says (checked)", flush=True)
        if viewing:
            view = self.solo_view(task)
            for config in viewing:
                self.replace_model(config, solo_view=view)
            loading = [c for c in self.solo_backed() if c.needs_solo_checkpoint()]
        if loading:
            narrower = all(c.widens_solo_inputs() for c in loading)
            # a checkpoint set on a model config (model.checkpoint=...) is checked like solo.checkpoint
            for config in loading:
                if config.checkpoint is not None:
                    setting = "model.checkpoint" if config is self.actor else "critic_model.checkpoint"
                    self.solo_checkpoint(task, narrower, given=config.checkpoint, given_as=setting)
                    self.write_record(setting, checkpoint_record(config.checkpoint))  # by content, as solo's
            unset = [c for c in loading if c.checkpoint is None]
            if unset:
                checkpoint = self.solo_checkpoint(task, narrower)
                for config in unset:
                    self.replace_model(config, checkpoint=checkpoint)
                self.record_prerequisite("solo", checkpoint)

    def check_neighbours(self, task: str) -> None:
        """The profile's N_i mask of each group's observation: a bool tensor of its shape,
        neither empty nor everything (``tasks/neighbours.py``; the solo view checks more)."""
        profile, experiment = profile_of(task), self.experiment
        if profile.neighbours is None:
            return
        for group in experiment.group_map:
            if (group, "observation") in experiment.observation_spec.keys(True, True):
                shape = experiment.observation_spec[group, "observation"].shape[1:]
                neighbour_mask(profile, experiment.task.config, shape, f"{task} ({group}/observation)")

    def check_plugin(self, task: str) -> None:
        """What the check command checks of a plugin's task, before anything trains, in its
        order: where a model holds the solo network (which the counterpart trains), the
        counterpart against the paper's condition and the N_i mask over whole counterpart and
        team episodes; its metrics as a run reads them."""
        profile, experiment = profile_of(task), self.experiment
        if self.solo_backed():
            check_counterpart(experiment.task, experiment.group_map, experiment.observation_spec,
                              experiment.action_spec, experiment.continuous_actions)
        with preserved_random_state():
            for group in experiment.group_map:
                if (group, "observation") not in experiment.observation_spec.keys(True, True):
                    continue
                shape = experiment.observation_spec[group, "observation"].shape[1:]
                where = f"{task} ({group}/observation)"
                agents = len(experiment.group_map[group])
                mask = alone = None
                if profile.neighbours is not None and self.solo_backed():
                    mask = neighbour_mask(profile, experiment.task.config, shape, where)
                    alone = check_mask_in_counterpart(experiment.task, group, shape, mask, where,
                                                      experiment.continuous_actions, envs=counterpart_envs(agents))
                team_mask = None if team_of_one(agents) else mask  # a team of one: said at the start
                for note in check_team_episodes(experiment.task, profile, group, shape, team_mask, alone, where,
                                                experiment.continuous_actions):
                    print(f"[benchmarl-mates] note: {note}", flush=True)  # the check's notes, in the same words

    def solo_view(self, task: str) -> Dict:
        """Where N_i is in the observation and what the task's single-agent counterpart
        shows there (``tasks/solo_view.py``), read once from the counterpart."""
        experiment = self.experiment
        (group,) = experiment.group_map
        key = "observation"
        shape = experiment.observation_spec[group, key].shape[1:]
        with preserved_random_state():
            view = read_solo_view(experiment.task, group, key, shape, experiment.continuous_actions)
        return {"key": key, **view}

    def record_plan(self) -> None:
        """Under Hydra, the job's ``plan.json`` (what the run reads, written by the job's check)
        recorded by its digest, so that its readers refuse one changed since. A restored run
        keeps the plan it was trained by (its job's new plan names the restore)."""
        if not HydraConfig.initialized() or self.experiment.config.restore_file is not None:
            return
        plan = Path(HydraConfig.get().runtime.output_dir) / PLAN_FILE
        if plan.is_file():
            self.write_record(PLAN_RECORD, file_record(plan))

    def copy_hydra_record(self) -> None:
        """Under Hydra, a run whose folder is not inside the job's output folder
        (``experiment.save_folder=<elsewhere>``) gets a copy of the job's ``.hydra`` record and
        plan beside its other records, so that the evaluator and the inspection find what
        composed it (they look up to 3 folders above a run)."""
        if not HydraConfig.initialized():
            return
        hydra = HydraConfig.get()
        output = Path(hydra.runtime.output_dir).resolve()
        folder = Path(self.experiment.folder_name).resolve()
        if output == folder or output in folder.parents or hydra.output_subdir is None:
            return
        shutil.copytree(output / hydra.output_subdir, folder / ".hydra", dirs_exist_ok=True)
        if (output / PLAN_FILE).is_file():
            shutil.copyfile(output / PLAN_FILE, folder / PLAN_FILE)

    def record_prerequisite(self, kind: str, checkpoint: str) -> None:
        """Records the ``kind`` checkpoint (its path, digest and frames, and whether it is a
        cache entry's, ``from_cache``, with the frames its entry's ``run.json`` says the run
        trained, or one the user gave as ``<kind>.checkpoint``): what
        ``benchmarl_mates.evaluate`` passes back as ``<kind>.checkpoint``, and compares."""
        self.prerequisites[kind] = str(Path(checkpoint).expanduser().resolve())
        settings = self.expert_settings if kind == "expert" else self.solo
        record = {**checkpoint_record(checkpoint), "from_cache": not settings.checkpoint}
        if record["from_cache"]:  # the frames its entry says it trained, as read now (Fig. 2's offset)
            record["run_frames"] = read_record(Path(checkpoint).resolve().parent.parent.parent).get("frames")
        self.write_record(kind, record)

    def write_record(self, name: str, record: Dict) -> None:
        """Adds ``record`` to ``<experiment folder>/prerequisites.json`` (all so far, atomically).
        A restored run continues in its own folder: there a record is never replaced by one of
        other content (the run would say it built on what its weights never came from)."""
        restoring = self.experiment.config.restore_file is not None
        if restoring and name not in self.records:
            recorded = read_prerequisites(self.experiment.folder_name).get(name)
            if recorded is not None and recorded.get("sha256") != record.get("sha256"):
                where = Path(self.experiment.folder_name) / PREREQUISITES_FILE
                raise ChangedInputError(
                    f"experiment.restore_file={self.experiment.config.restore_file}: the run was built on {name} "
                    f"{recorded.get('path') or recorded.get('source')} ({where}), this one would build on "
                    f"{record.get('path') or record.get('source')}: give the recorded one ({name}.checkpoint=... for a "
                    "prerequisite) or restore with the settings the run was trained with.")
        self.records[name] = record
        write_prerequisites(self.experiment.folder_name, self.records)

    def solo_checkpoint(self, task: str, narrower_observation: bool = False, given: Optional[str] = None,
                        given_as: Optional[str] = None) -> str:
        """``given`` (by the setting ``given_as``), else ``solo.checkpoint`` if set, else the
        solo phase's (trained now or reused), checked against this run
        (``prerequisites.settings.resolve_checkpoint``)."""
        settings = self.solo if given is None else dataclasses.replace(self.solo, checkpoint=given)
        phase = self.solo_phase(task) if not settings.checkpoint or task in PROFILES else None
        experiment = self.experiment
        return resolve_checkpoint(
            "solo",
            settings,
            phase,
            given_as=given_as,
            groups=list(experiment.group_map),
            observation=spec_shapes(experiment.observation_spec),
            action=spec_shapes(experiment.action_spec),
            narrower_observation=narrower_observation,
            **self.solo_checks(),
        )

    def solo_checks(self) -> Dict[str, Any]:
        """What this algorithm's solo checkpoint must hold beyond its record and shapes
        (arguments of ``check_prerequisite_checkpoint``): the loss family of its solo
        algorithm, read from the checkpoint's own contents; as many stacked Q-networks as the
        loss has slots (ISAC)."""
        checks: Dict[str, Any] = {"family": DESCRIPTIONS[self.description.solo].family}
        critic = self.description.critic_network
        if self.description.critic != CENTRALISED_CRITIC and critic is not None and critic.slots is not None:
            checks["q_networks"] = getattr(self.config, critic.slots)
        return checks

    def solo_networks(self, task: str) -> Tuple[Dict, Dict]:
        """The solo actor's and critic's model config dicts: the models' backbones, or the
        task's solo network for a model that holds none."""
        def network(config) -> Dict:
            if isinstance(config, SoloBackedConfig):
                return config.backbone
            return profile_of(task).solo_network()

        return network(self.actor), network(self.critic)

    def solo_phase(self, task: str) -> PrerequisiteRun:
        experiment = self.experiment
        actor, critic = self.solo_networks(task)
        return solo_phase(
            task_name=task,
            task_config=experiment.task.config,
            algorithm_config=plain_algorithm_config(self.config, self.description.solo),
            actor=actor,
            critic=critic,
            experiment_config=experiment.config,
            seed=experiment.seed,
            settings=self.solo,
        )

    def attach_callbacks(self, callbacks) -> None:
        present = {type(c) for c in self.experiment.callbacks}
        for callback in callbacks:
            if type(callback) not in present:
                callback.experiment = self.experiment
                self.experiment.callbacks = [*self.experiment.callbacks, callback]


class PegMarlStep(PrerequisiteStep):
    """PegMARL's step: its settings first, then the solo policy's demonstrations (saved
    beside the solo phase's cache entry, ``prerequisites/demonstrations.py``)."""

    reads_solo_phase = True

    def check_settings(self) -> List[str]:
        self.settings = settings_from("pegmarl", PegMarlSettings, self.config.pegmarl)  # before the solo phase
        return super().check_settings()

    def prepare_own(self, task: str) -> None:
        checkpoint = self.solo_checkpoint(task)
        demonstrations = Demonstrations(
            solo=self.solo_phase(task),
            checkpoint=checkpoint,
            transitions=self.settings.demonstrations,
            deterministic=self.settings.deterministic_demonstrations,
        )
        self.demonstrations = demonstrations.load()
        self.record_prerequisite("solo", checkpoint)  # the policy the demonstrations came from
        self.write_record("demonstrations", {**file_record(demonstrations.path),
                                             "transitions": self.settings.demonstrations})


class R2bcStep(PrerequisiteStep):
    """R2BC's step: its settings first, then its expert, Classic MARL of this run's
    algorithm on the team's task (trained now or reused; ``expert.*``)."""

    def check_settings(self) -> List[str]:
        self.r2bc_settings = settings_from("r2bc", R2bcSettings, self.config.r2bc)  # before any training
        self.expert_settings = settings_from("expert", RunSettings, self.config.expert)
        lines = super().check_settings()
        self.check_prerequisite_settings("expert", self.expert_settings, algorithm_name(self.config))
        if not self.experiment.config.evaluation_deterministic_actions:
            raise ValueError(
                "R2BC evaluates the learner alone through deterministic actions: set "
                "experiment.evaluation_deterministic_actions=true."
            )
        return lines

    def prepare_own(self, task: str) -> None:
        experiment = self.experiment
        network = profile_of(task).solo_network()
        run = configured_run(
            "expert",
            self.expert_settings,
            task_name=task,
            task_config=dict(experiment.task.config),
            algorithm_config=plain_algorithm_config(self.config, algorithm_name(self.config)),
            actor=network,
            critic=network,
            experiment_config=experiment.config,
            seed=experiment.seed,
        )
        (group,) = experiment.group_map
        checkpoint = resolve_checkpoint(
            "expert", self.expert_settings, run, groups=[group],
            observation=spec_shapes(experiment.observation_spec), action=spec_shapes(experiment.action_spec),
            agents=len(experiment.group_map[group]), team_key=profile_of(task).team_key,
        )
        self.record_prerequisite("expert", checkpoint)


def step_class(config) -> Optional[type]:
    """The prerequisite step of ``config``'s algorithm (``None``: not one of this package's)."""
    algorithm = config.associated_class()
    return next((s for base, s in ((R2bc, R2bcStep), (PegMarl, PegMarlStep), (MatesAlgorithm, PrerequisiteStep))
                 if issubclass(algorithm, base)), None)


def prepare(config, experiment) -> Prepared:
    """Runs the prerequisite step of ``config``'s algorithm for ``experiment``; returns what
    its algorithm's constructor is handed."""
    return step_class(config)(config, experiment).run()
