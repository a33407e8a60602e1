"""VMAS Navigation with every agent spawned in the middle three quarters of the map (a variant the
paper did not run), as a task for MATES, declared by this package's entry point."""
from benchmarl.environments import Task
from benchmarl.environments.vmas.common import VmasClass
from torchrl.envs.libs.vmas import VmasEnv
from vmas.scenarios.navigation import Scenario as Navigation

from benchmarl_mates.tasks.plugins import MatesTask
from benchmarl_mates.tasks.profile import TaskProfile
from benchmarl_mates.tasks.vmas import benchmarl_mlp, navigation_episode, navigation_neighbours


class CrowdedScenario(Navigation):
    """Navigation whose agents and goals are placed within [-spawn, spawn]^2."""

    def make_world(self, batch_dim, device, spawn=0.75, **kwargs):
        return super().make_world(batch_dim, device, world_spawning_x=spawn, world_spawning_y=spawn, **kwargs)


class CrowdedClass(VmasClass):
    def get_env_fun(self, num_envs, continuous_actions, seed, device):
        config = dict(self.config)
        return lambda: VmasEnv(scenario=CrowdedScenario(), num_envs=num_envs, continuous_actions=continuous_actions,
                               seed=seed, device=device, categorical_actions=True, clamp_actions=True, **config)


class CrowdedTask(Task):
    CROWDED_NAVIGATION = None

    @staticmethod
    def associated_class():
        return CrowdedClass


TASK = MatesTask(
    name="vmas/crowded_navigation",
    task=CrowdedTask.CROWDED_NAVIGATION,
    # the task config: task.<field>=... overrides these
    defaults={"max_steps": 100, "n_agents": 8, "spawn": 0.75, "collisions": True, "agents_with_same_goal": 1,
              "split_goals": False, "observe_all_goals": False, "shared_rew": False, "lidar_range": 0.35,
              "agent_radius": 0.1},
    profile=TaskProfile(
        # the same task alone: one agent, its own goal; the same 18 features (the lidar reads nothing)
        counterpart=lambda config: {**config, "n_agents": 1},
        solo_network=benchmarl_mlp,  # BenchMARL's MLP [256, 256]
        episode_metrics=navigation_episode,  # steps to complete, completion, collisions
        headline="steps_to_complete",
        lower_is_better=("steps_to_complete", "collisions"),  # solo.select=best_headline minimises steps
        neighbours=navigation_neighbours,  # N_i: the 12 agent-lidar rays after o_i's 6 features
        # task.<field> checked before the env is built (rules: benchmarl_mates.option_checks.RULES)
        fields={"max_steps": "count", "n_agents": "count", "spawn": "positive", "lidar_range": "positive"},
    ),
)
