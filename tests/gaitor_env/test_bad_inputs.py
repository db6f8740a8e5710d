"""Bad input to the env API gets a clear error before any work starts (issue 24).

One row per bad input: the call, the exception type, and a piece of the message that names the
offending field or file. No row runs an episode; the env rows share one constructed env.
"""

from __future__ import annotations

import functools
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import gaitor_env  # noqa: F401  (registers GaitorPallet-v0)
from gaitor_env import constants as C
from gaitor_env.commands import Command, CommandSchedule
from gaitor_env.config import EnvConfig
from gaitor_env.constants import ENV_ID
from gaitor_env.height_map import HeightMapConfig
from gaitor_env.pallet_env import GaitorPalletEnv
from gaitor_env.terrain import (
    MAX_COURSE_FILE_BYTES,
    MAX_PALLETS,
    Pallet,
    RandomCourseConfig,
    TerrainSpec,
)

NAN, INF = math.nan, math.inf
PALLET = {"center": [2.0, 0.0], "size": [0.5, 0.5], "height": 0.05}


@functools.cache
def grid_course(count: int) -> dict:
    """A course of ``count`` touching 0.5 m pallets in rows of 10 ahead of the start (shared:
    do not change it)."""
    pallets = [{"center": [2.0 + 0.5 * (i // 10), -2.25 + 0.5 * (i % 10)], "size": [0.5, 0.5],
                "height": 0.05} for i in range(count)]
    return {"pallets": pallets, "goal_x": 3.0 + 0.5 * (count // 10)}


def course(**changes) -> dict:
    return {"pallets": [dict(PALLET)], "goal_x": 4.0, **changes}


def pallet(**changes) -> dict:
    return course(pallets=[{**PALLET, **changes}])


@pytest.fixture(scope="module")
def env():
    env = GaitorPalletEnv(terrain=TerrainSpec.flat(), command={"vx": 0.3})
    yield env
    env.close()


# --- terrain: dicts, specs and course files --------------------------------------------------

TERRAIN_CASES = {
    "100k pallets (dict)": (lambda: TerrainSpec.from_dict(grid_course(100_000)),
                            ValueError, f"at most {MAX_PALLETS} pallets"),
    "1001 pallets (spec)": (lambda: TerrainSpec(pallets=[Pallet((2.0 + i, 0.0), (1.0, 1.0), 0.05)
                                                         for i in range(MAX_PALLETS + 1)],
                                                goal_x=2000.0),
                            ValueError, "MAX_PALLETS"),
    "nan height": (lambda: TerrainSpec.from_dict(pallet(height=NAN)), ValueError,
                   "pallets[0].height"),
    "inf yaw": (lambda: TerrainSpec.from_dict(pallet(yaw=INF)), ValueError, "pallets[0].yaw"),
    "nan size": (lambda: TerrainSpec.from_dict(pallet(size=[NAN, 1.0])), ValueError,
                 "pallets[0].size[0]"),
    "overlap": (lambda: TerrainSpec.from_dict(course(pallets=[PALLET, {**PALLET, "center":
                                                                      [2.2, 0.1]}])),
                ValueError, "pallets[0] and pallets[1] overlap"),
    "nan goal": (lambda: TerrainSpec.from_dict(course(goal_x=NAN)), ValueError, "goal_x"),
    "nan friction": (lambda: TerrainSpec.from_dict(course(friction=NAN)), ValueError,
                     "friction"),
    "nan start": (lambda: TerrainSpec.from_dict(course(start=[0.0, NAN, 0.0])), ValueError,
                  "start[1]"),
    "pallets not a list": (lambda: TerrainSpec.from_dict(course(pallets=3)), ValueError,
                           "pallets must be a list"),
    "terrain an int": (lambda: TerrainSpec.coerce(7), TypeError, "terrain must be"),
}


@pytest.mark.parametrize("call, error, match", TERRAIN_CASES.values(), ids=TERRAIN_CASES.keys())
def test_bad_terrain_is_refused(call, error, match):
    with pytest.raises(error, match=match.replace("[", r"\[").replace("]", r"\]")):
        call()


def test_a_directory_is_not_a_course_file(tmp_path):
    with pytest.raises(IsADirectoryError, match="is a directory; a course JSON file was expected"):
        TerrainSpec.from_json(tmp_path)


def test_an_oversized_course_file_is_refused_unread(tmp_path):
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(grid_course(10)) + " " * MAX_COURSE_FILE_BYTES)
    with pytest.raises(ValueError, match="huge.json.*MAX_COURSE_FILE_BYTES"):
        TerrainSpec.from_json(path)


def test_a_binary_course_file_is_not_json(tmp_path):
    path = tmp_path / "binary.json"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match="binary.json.*not valid JSON"):
        TerrainSpec.from_json(path)


def test_a_100k_pallet_course_file_is_refused(tmp_path):
    path = tmp_path / "100k.json"
    path.write_text(json.dumps(grid_course(100_000), separators=(",", ":")))
    with pytest.raises(ValueError, match="100k.json"):
        TerrainSpec.from_json(path)


@pytest.mark.parametrize("terrain, error, match", [
    (grid_course(100_000), ValueError, "MAX_PALLETS"),
    (".", IsADirectoryError, "is a directory"),
    ("/no/such/course.json", FileNotFoundError, "course.json"),
], ids=["100k pallets", "directory", "missing file"])
def test_gym_make_refuses_a_bad_course_before_building_the_model(terrain, error, match):
    with pytest.raises(error, match=match):
        gym.make(C.ENV_ID, terrain=terrain)


def test_200_and_max_pallet_courses_still_load(tmp_path):
    path = tmp_path / "200.json"
    path.write_text(json.dumps(grid_course(200)))
    assert len(TerrainSpec.from_json(path).pallets) == 200
    big = TerrainSpec.from_dict(grid_course(MAX_PALLETS))
    big.to_json(tmp_path / "max.json")  # the largest course, as to_json writes it, fits a file
    assert TerrainSpec.from_json(tmp_path / "max.json") == big


def test_the_overlap_check_names_the_first_pair_as_before():
    # pallets 1 and 3 overlap, and so do 2 and 3: the lexicographically first pair is named
    pallets = [{**PALLET, "center": [2.0 + x, y]} for x, y in
               [(0, 0), (2, 0), (2.3, 0.3), (2.2, 0.1)]]
    with pytest.raises(ValueError, match=r"pallets\[1\] and pallets\[2\] overlap"):
        TerrainSpec.from_dict(course(pallets=pallets))


# --- env config ------------------------------------------------------------------------------

CONFIG_CASES = {
    "kp nan": ({"kp_nm_per_rad": NAN}, ValueError, "EnvConfig.kp_nm_per_rad"),
    "kd inf": ({"kd_nms_per_rad": INF}, ValueError, "EnvConfig.kd_nms_per_rad"),
    "kp negative": ({"kp_nm_per_rad": -1.0}, ValueError, "kp_nm_per_rad must be a finite number"),
    "physics dt nan": ({"physics_dt_s": NAN}, ValueError, "EnvConfig.physics_dt_s"),
    "control dt not a multiple": ({"control_dt_s": 0.0026}, ValueError, "whole multiple"),
    "torque limit negative": ({"torque_limit_nm": -1.0}, ValueError, "torque_limit_nm"),
    "torque limit nan": ({"torque_limit_nm": NAN}, ValueError, "torque_limit_nm"),
    "payload nan": ({"added_base_mass_kg": NAN}, ValueError, "added_base_mass_kg"),
    "payload below -10 kg": ({"added_base_mass_kg": -10.5}, ValueError, "added_base_mass_kg"),
    "episode nan": ({"episode_seconds": NAN}, ValueError, "episode_seconds"),
    "min height nan": ({"min_base_height_m": NAN}, ValueError, "min_base_height_m"),
    "tilt nan": ({"max_tilt_rad": NAN}, ValueError, "max_tilt_rad"),
    "joint noise negative": ({"joint_noise_rad": -0.1}, ValueError, "joint_noise_rad"),
    "settle inf": ({"settle_seconds": INF}, ValueError, "settle_seconds"),
    "drop offset nan": ({"start_height_offset_m": NAN}, ValueError, "start_height_offset_m"),
    "contact threshold nan": ({"contact_force_threshold_n": NAN}, ValueError,
                              "contact_force_threshold_n"),
    "sigma zero": ({"reward_tracking_sigma": 0.0}, ValueError, "reward_tracking_sigma"),
    "gain a string": ({"kp_nm_per_rad": "300"}, ValueError, "kp_nm_per_rad"),
    "flag a string": ({"terminate_on_success": "yes"}, TypeError, "terminate_on_success"),
    "height map a dict": ({"height_map": {}}, TypeError, "EnvConfig.height_map"),
    "scan period zero": ({"height_map_period_ticks": 0}, ValueError, "height_map_period_ticks"),
    "render width zero": ({"render_width": 0}, ValueError, "render_width"),
    "render width a string": ({"render_width": "640"}, ValueError, "render_width"),
    "render height huge": ({"render_height": 100_000}, ValueError, "render_height"),
    "unknown reward term": ({"reward_weights": (("speed", 1.0),)}, ValueError,
                            "reward_weights"),
    "nan reward weight": ({"reward_weights": (("alive", NAN),)}, ValueError,
                          "reward_weights['alive']"),
}


@pytest.mark.parametrize("fields, error, match", CONFIG_CASES.values(), ids=CONFIG_CASES.keys())
def test_bad_env_config_is_refused_with_the_field_named(fields, error, match):
    with pytest.raises(error, match=match.replace("[", r"\[").replace("]", r"\]")):
        EnvConfig(**fields)
    # the same through gym.make's keyword arguments, before any MuJoCo work
    with pytest.raises(error, match=match.replace("[", r"\[").replace("]", r"\]")):
        gym.make(C.ENV_ID, **fields)


def test_config_must_be_an_env_config():
    with pytest.raises(TypeError, match="config must be an EnvConfig"):
        GaitorPalletEnv(config={"kp_nm_per_rad": 300.0})


def test_good_config_values_still_pass():
    config = EnvConfig(kp_nm_per_rad=0, kd_nms_per_rad=8, torque_limit_nm=60.0,
                       added_base_mass_kg=5.0, start_height_offset_m=0.1,
                       height_map=HeightMapConfig())
    assert config.kp_nm_per_rad == 0 and config.substeps == 5


# --- commands and schedules ------------------------------------------------------------------

COMMAND_CASES = {
    "nan time drops no keyframe": ([{"t": 0, "vx": 0.1}, {"t": NAN, "vx": 0.2},
                                    {"t": 2, "vx": 0.3}], ValueError, "entry 1: 't'"),
    "inf time": ([{"t": 0}, {"t": INF}], ValueError, "entry 1: 't'"),
    "string time": ([{"t": "0", "vx": 0.1}], ValueError, "entry 0: 't'"),
    "bool time": ([{"t": False}], ValueError, "entry 0: 't'"),
    "missing time": ([{"vx": 0.1}], ValueError, "entry 0"),
    "nan vx": ({"vx": NAN}, ValueError, "'vx' must be a finite number"),
    "inf cadence": ({"cadence": INF}, ValueError, "'cadence' must be a finite number"),
    "nan gait": ({"gait": NAN}, ValueError, "'gait'"),
    "yaw rate out of range": ({"yaw_rate": 5.0}, ValueError, "'yaw_rate' must be in"),
    "nan vy in a schedule": ([{"t": 0, "vy": NAN}], ValueError, "'vy'"),
    "a string": ("vx=0.5", TypeError, "command must be"),
    "a string value": ({"vx": "0.5"}, ValueError, "'vx' must be a finite number"),
    "a bool value": ({"gait": True}, ValueError, "'gait' must be a finite number"),
}


@pytest.mark.parametrize("command, error, match", COMMAND_CASES.values(),
                         ids=COMMAND_CASES.keys())
def test_bad_commands_are_refused(command, error, match):
    with pytest.raises(error, match=match):
        CommandSchedule.coerce(command)
    with pytest.raises(error, match=match):
        GaitorPalletEnv(command=command)


def test_a_schedule_of_dicts_is_not_a_schedule_of_commands():
    with pytest.raises(TypeError, match="entry 0 must be a Command"):
        CommandSchedule(times=(0.0,), commands=({"vx": 0.1},))


def test_good_schedules_still_pass():
    schedule = CommandSchedule.coerce([{"t": 0, "vx": 0.1}, {"t": np.float64(1.5), "vx": 0.2}])
    assert schedule.times == (0.0, 1.5) and schedule.at(2.0)[0] == 0.2
    assert CommandSchedule.constant(Command(vx=1)).at(0.0)[0] == 1.0
    assert Command(vx=np.float32(0.5), gait=np.int64(0)).to_dict()["vx"] == 0.5


# --- reset, push, render ---------------------------------------------------------------------

RESET_CASES = {
    "string seed": ({"seed": "1"}, TypeError, "reset seed"),
    "float seed": ({"seed": 1.5}, TypeError, "reset seed"),
    "numpy seed": ({"seed": np.int64(1)}, TypeError, "reset seed"),
    "negative seed": ({"seed": -1}, ValueError, "reset seed"),
    "options a list": ({"options": [("terrain", None)]}, TypeError, "reset options"),
    "unknown option": ({"options": {"course": {}}}, ValueError, "unknown reset option"),
    "nan pallet height": ({"options": {"terrain": pallet(height=NAN)}}, ValueError,
                          "pallets[0].height"),
    "100k pallets": ({"options": {"terrain": grid_course(100_000)}}, ValueError, "MAX_PALLETS"),
    "nan command time": ({"options": {"command": [{"t": 0}, {"t": NAN}]}}, ValueError,
                         "entry 1: 't'"),
    "missing course file": ({"options": {"terrain": "/no/such/course.json"}},
                            FileNotFoundError, "course.json"),
}


@pytest.mark.parametrize("kwargs, error, match", RESET_CASES.values(), ids=RESET_CASES.keys())
def test_bad_reset_arguments_are_refused(env, kwargs, error, match):
    with pytest.raises(error, match=match.replace("[", r"\[").replace("]", r"\]")):
        env.reset(**kwargs)


PUSH_CASES = {
    "nan force": (([1.0, NAN], 0.1), "push force"),
    "huge force": (([1e30, 0.0], 0.1), "push force"),
    "force of 4": (([1.0, 0.0, 0.0, 0.0], 0.1), "push force"),
    "string force": (("ab", 0.1), "push force"),
    "nan seconds": (([10.0, 0.0], NAN), "push seconds"),
    "string seconds": (([10.0, 0.0], "1"), "push seconds"),
    "huge seconds": (([10.0, 0.0], 1e300), "push seconds"),
    "zero seconds": (([10.0, 0.0], 0.0), "push seconds"),
}


@pytest.mark.parametrize("args, match", PUSH_CASES.values(), ids=PUSH_CASES.keys())
def test_bad_pushes_are_refused(env, args, match):
    with pytest.raises(ValueError, match=match):
        env.push(*args)


def test_a_good_push_is_taken(env):
    env.push([10.0, 0.0], 0.1)
    assert env._push_ticks == 40


def test_human_rendering_without_a_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match="render_mode='human' needs a display"):
        GaitorPalletEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_mode='human' needs a display"):
        gym.make(ENV_ID, render_mode="human")  # not Gymnasium's "pygame is not installed"


def test_a_render_larger_than_the_default_buffer_works():
    env = GaitorPalletEnv(terrain=TerrainSpec.flat(), command={"vx": 0.3},
                          render_mode="rgb_array", render_width=1280, render_height=720)
    try:
        env.reset(seed=0)
        assert env.render().shape == (720, 1280, 3)
    finally:
        env.close()


RANDOM_COURSE_CASES = {
    "count-zero": ({"num_pallets": (0, 2)}, "RandomCourseConfig.num_pallets"),
    "count-reversed": ({"num_pallets": (4, 1)}, "RandomCourseConfig.num_pallets"),
    "count-float": ({"num_pallets": (1.0, 3)}, "RandomCourseConfig.num_pallets"),
    "count-huge": ({"num_pallets": (1, 100_000)}, "RandomCourseConfig.num_pallets"),
    "height-nan": ({"height_m": (NAN, 0.1)}, "RandomCourseConfig.height_m"),
    "height-reversed": ({"height_m": (0.1, 0.02)}, "RandomCourseConfig.height_m"),
    "length-zero": ({"length_m": (0.0, 1.0)}, "RandomCourseConfig.length_m"),
    "width-one-number": ({"width_m": (1.2,)}, "RandomCourseConfig.width_m"),
    "yaw-inf": ({"max_yaw_rad": INF}, "RandomCourseConfig.max_yaw_rad"),
    "touch-probability": ({"touch_probability": 1.5}, "RandomCourseConfig.touch_probability"),
    "friction-zero": ({"friction": 0.0}, "RandomCourseConfig.friction"),
    "friction-nan": ({"friction": NAN}, "RandomCourseConfig.friction"),
}


@pytest.mark.parametrize("fields, match", RANDOM_COURSE_CASES.values(),
                         ids=RANDOM_COURSE_CASES.keys())
def test_bad_random_course_configs_are_refused_with_the_field_named(fields, match):
    course = RandomCourseConfig(**fields)  # a plain value; the env checks what it is given
    with pytest.raises(ValueError, match=match):
        EnvConfig(random_course=course)
    with pytest.raises(ValueError, match=match):
        gym.make(C.ENV_ID, random_course=course)


def test_the_default_random_course_config_passes_and_samples():
    config = EnvConfig(random_course=RandomCourseConfig(num_pallets=(2, 2), friction=0.6))
    course = config.random_course.sample(np.random.default_rng(0))
    assert len(course.pallets) == 2 and course.friction == 0.6
