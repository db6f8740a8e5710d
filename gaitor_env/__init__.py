"""GaitorPallet-v0: ANYmal C on pallet terrain in MuJoCo, as a Gymnasium environment.

Importing this package registers ``GaitorPallet-v0``::

    import gymnasium as gym
    import gaitor_env  # noqa: F401

    env = gym.make("GaitorPallet-v0", terrain="course.json", command={"vx": 0.5, "gait": 1})
"""

import gymnasium as gym

from gaitor_env.commands import Command, CommandSchedule
from gaitor_env.constants import CONTROL_DT_S, DEFAULT_EPISODE_SECONDS, ENV_ID, JOINT_NAMES, LEGS
from gaitor_env.height_map import HeightMap, HeightMapConfig
from gaitor_env.pallet_env import EnvConfig, GaitorPalletEnv
from gaitor_env.state import RobotState
from gaitor_env.terrain import Pallet, RandomCourseConfig, TerrainSpec


def make_pallet_env(**kwargs) -> GaitorPalletEnv:
    """``gym.make``'s entry point: the env itself. A function, not the class, so that Gymnasium
    passes ``render_mode`` through and the env's own check answers it (without a display,
    ``render_mode="human"`` says so, instead of Gymnasium wrapping the env in its
    pygame-based HumanRendering)."""
    return GaitorPalletEnv(**kwargs)


if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="gaitor_env:make_pallet_env",
        max_episode_steps=int(round(DEFAULT_EPISODE_SECONDS / CONTROL_DT_S)),
    )

__all__ = [
    "CONTROL_DT_S", "Command", "CommandSchedule", "ENV_ID", "EnvConfig", "GaitorPalletEnv",
    "HeightMap", "HeightMapConfig", "JOINT_NAMES", "LEGS", "Pallet", "RandomCourseConfig",
    "RobotState", "TerrainSpec",
]
