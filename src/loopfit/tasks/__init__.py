"""Tasks: regions, costs, the task definition, profiles, the named registry and the robustness
variants (:mod:`loopfit.tasks.robustness`)."""

from loopfit.tasks.base import Task
from loopfit.tasks.costs import (
    AbsoluteInputCost,
    AvoidanceCost,
    Cost,
    MinimumTimeCost,
    QuadraticCost,
    SumCost,
    Tanh2Cost,
)
from loopfit.tasks.from_gym import GymPlant, RewardCost, task_from_gym, taxi_env_id
from loopfit.tasks.gym_env import TaskEnv, TaskVectorEnv, env_id, register_envs
from loopfit.tasks.noise import GaussianNoise, NoiseSum, UniformNoise
from loopfit.tasks.picture import has_picture, render_frame
from loopfit.tasks.profile import LQRWeights, PIDPreset, PIDStructure, TaskProfile
from loopfit.tasks.regions import Box
from loopfit.tasks.registry import (
    discover_tasks,
    judging_task,
    make_task,
    register_task,
    task_names,
)
from loopfit.tasks.robustness import (
    DelayPlant,
    observation_ranges,
    robustness_variants,
    with_input_delay,
    with_parameter_change,
    with_sensor_noise,
)

discover_tasks()  # every task module registers its tasks
register_envs()

__all__ = [
    "AbsoluteInputCost",
    "AvoidanceCost",
    "Box",
    "Cost",
    "DelayPlant",
    "GaussianNoise",
    "GymPlant",
    "LQRWeights",
    "MinimumTimeCost",
    "NoiseSum",
    "PIDPreset",
    "PIDStructure",
    "QuadraticCost",
    "RewardCost",
    "SumCost",
    "Tanh2Cost",
    "Task",
    "TaskEnv",
    "TaskProfile",
    "TaskVectorEnv",
    "UniformNoise",
    "env_id",
    "has_picture",
    "judging_task",
    "make_task",
    "observation_ranges",
    "register_envs",
    "register_task",
    "render_frame",
    "robustness_variants",
    "task_from_gym",
    "task_names",
    "taxi_env_id",
    "with_input_delay",
    "with_parameter_change",
    "with_sensor_noise",
]
