"""The evaluation suite's parts: its categories and seeds, the hand-made shapes, the drift
metric, the stepped and turning schedules, the rows and the table
(tests/gaitor/test_suite_cli.py runs the command line)."""

import dataclasses
import math

import numpy as np
import pytest

from gaitor_env import metrics
from gaitor_env.commands import CommandSchedule
from gaitor_env.evaluation import EpisodeResult
from gaitor_env.shapes import SHAPE_FAMILIES, shape_course
from gaitor_env.suite import (
    CATEGORIES,
    CATEGORY_KEYS,
    LATERAL_MPS,
    YAW_RATE_RPS,
    Category,
    mean_scheduled_vx,
    ratio_row,
    stepped_labels_command,
    suite,
    suite_markdown,
    turns_command,
)
from gaitor_env.sweep import run_sweep
from gaitor_env.terrain import MAX_PALLET_HEIGHT_M, RandomCourseConfig

EPISODES = {"trot-0.3": 30, "trot-0.45": 30, "trot-0.6": 30, "crawl-0.1": 20,
            "crawl-0.15": 20, "crawl-0.2": 20, "pace-0.1": 10, "pace-0.2": 10, "pace-0.3": 10,
            "shape-long": 10, "shape-turned": 10, "shape-step-up": 10, "shape-step-down": 10,
            "flat-turns": 10, "stepped-labels": 10, "friction-0.7": 30, "straight-10m": 10}


def test_the_suite_has_the_issues_categories_and_episode_counts():
    assert {c.key: c.episodes for c in CATEGORIES} == EPISODES
    assert list(CATEGORY_KEYS) == list(EPISODES)
    assert len({c.name for c in CATEGORIES}) == len(CATEGORIES)
    by_key = {c.key: c for c in CATEGORIES}
    for gait, speeds in (("trot", (0.3, 0.45, 0.6)), ("crawl", (0.1, 0.15, 0.2))):
        for v in speeds:
            c = by_key[f"{gait}-{v:g}"]
            assert (c.gait, c.speed_mps, c.terrain_source, c.terrain) == (gait, v, "random", None)
            assert c.command == {"vx": v, "gait": 1.0 if gait == "trot" else 0.0}
    for v in (0.1, 0.2, 0.3):
        pace = by_key[f"pace-{v:g}"]
        assert pace.command == {"vx": v, "gait": -1.0} and pace.terrain["pallets"] == []
    friction = by_key["friction-0.7"]
    assert friction.env_kwargs["random_course"].friction == 0.7 and friction.speed_mps == 0.5
    straight = by_key["straight-10m"]
    assert straight.terrain["goal_x"] == 10.0 and straight.command == {"vx": 0.5, "gait": 1.0}
    assert straight.max_seconds == 35.0  # 1.5x the 20 s the line takes, plus 5 s
    assert [c.straight for c in CATEGORIES].count(False) == 1  # the turns only


def test_the_parts_have_disjoint_seeds_and_episodes_can_be_capped():
    validation, test = suite("validation"), suite("test")
    assert [c.key for c in validation] == [c.key for c in test] == list(CATEGORY_KEYS)
    for v, t in zip(validation, test, strict=True):
        assert v.seeds == list(range(1000, 1000 + v.episodes))
        assert t.seeds == list(range(t.episodes))
        assert not set(v.seeds) & set(t.seeds)
    some = suite("validation", ["pace-0.3", "trot-0.3"], max_episodes=3)
    assert [(c.key, c.seeds) for c in some] == [("trot-0.3", [1000, 1001, 1002]),
                                                ("pace-0.3", [1000, 1001, 1002])]
    with pytest.raises(ValueError, match="unknown suite part"):
        suite("train")
    with pytest.raises(ValueError, match="unknown categories"):
        suite("test", ["trot-0.5"])
    with pytest.raises(ValueError, match="max_episodes"):
        suite("test", max_episodes=0)


@pytest.mark.parametrize("family", SHAPE_FAMILIES)
def test_shapes_are_valid_deterministic_and_differ_between_the_parts(family):
    key = "shape-" + family.replace("_", "-")
    (validation,), (test,) = suite("validation", [key]), suite("test", [key])
    shapes = {part: [shape_course(family, s) for s in c.seeds]
              for part, c in (("validation", validation), ("test", test))}
    for course in shapes["validation"] + shapes["test"]:
        assert 0 < course.max_height <= MAX_PALLET_HEIGHT_M
        assert course.goal_x > max(p.x_extent()[1] for p in course.pallets)
        assert min(p.x_extent()[0] for p in course.pallets) >= 0.9  # the generator's first edge
    assert shape_course(family, 1003) == shapes["validation"][3]  # the same seed, the same one
    assert not set(shapes["validation"]) & set(shapes["test"])
    assert len(set(shapes["test"])) == len(shapes["test"])
    assert validation.terrain(1003) == shapes["validation"][3].to_dict()


def test_each_shape_family_is_what_the_generator_rarely_or_never_draws():
    generator = RandomCourseConfig()
    for seed in range(20):
        (long,) = shape_course("long", seed).pallets
        assert long.height == MAX_PALLET_HEIGHT_M and long.size[0] > generator.length_m[1]
        turned = shape_course("turned", seed).pallets
        assert all(0.25 <= abs(p.yaw) <= 0.5 for p in turned) and 1 <= len(turned) <= 2
        for family, sign in (("step_up", 1), ("step_down", -1)):
            first, second = shape_course(family, seed).pallets
            assert first.x_extent()[1] == pytest.approx(second.x_extent()[0], abs=1e-12)
            rise = second.height - first.height
            assert sign * rise >= (0.04 if family == "step_up" else 0.05) - 1e-12
    with pytest.raises(ValueError, match="unknown shape family"):
        shape_course("stairs", 0)
    with pytest.raises(ValueError, match="seed"):
        shape_course("long", -1)


def test_lateral_drift_of_a_straight_path_off_by_10_cm_per_metre_is_0_1():
    yaw = 0.7
    forward, left = np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw),
                                                                           math.cos(yaw)])
    s = np.linspace(0.0, 4.0, 50)[:, None]
    path = np.array([1.0, -2.0]) + s * forward - 0.1 * s * left  # drifting to the right
    distance, lateral = metrics.start_frame_displacement(path, yaw)
    assert distance == pytest.approx(4.0) and lateral == pytest.approx(-0.4)
    assert metrics.lateral_drift_per_m(lateral, distance) == pytest.approx(0.1)
    assert math.isnan(metrics.lateral_drift_per_m(0.1, 0.3))  # under 0.5 m: not measured
    assert math.isnan(metrics.lateral_drift_per_m(0.1, -2.0))


def test_the_stepped_labels_hold_each_label_5_s_as_the_speed_steps_down():
    command = stepped_labels_command()
    assert [k["t"] for k in command] == [0.0, 5.0, 10.0, 15.0, 20.0]
    assert [k["gait"] for k in command] == [1.0, 0.5, 0.0, -0.5, -1.0]
    speeds = [k["vx"] for k in command]
    assert speeds[0] == 0.3 and speeds[-1] == 0.05
    assert np.diff(speeds) == pytest.approx([-0.0625] * 4)
    schedule = CommandSchedule.coerce(command)
    assert schedule.at(4.99)[3] == 1.0 and schedule.at(5.0)[3] == 0.5  # held, not ramped
    assert schedule.at(17.5)[[0, 3]] == pytest.approx([0.1125, -0.5])
    assert mean_scheduled_vx(command, 25.0) == pytest.approx(0.175)
    assert mean_scheduled_vx(command, 7.5) == pytest.approx((0.3 * 5 + 0.2375 * 2.5) / 7.5)


def test_the_expert_walks_the_stepped_labels_speeds_in_its_own_gait():
    stepped = suite("test", ["stepped-labels"])[0]
    expert = stepped.for_controller("expert")
    assert stepped.for_controller("gaitor") is stepped
    assert (expert.key, expert.seeds, expert.gait) == (stepped.key, stepped.seeds, "trot")
    assert expert.name != stepped.name
    assert [k["vx"] for k in expert.command] == [k["vx"] for k in stepped.command]
    trot = CommandSchedule.coerce([{"t": 0.0, "vx": 0.3, "gait": 1.0}]).at(0.0)
    for t in (2.0, 7.0, 12.0, 17.0, 22.0):  # the trot's label and cadence in every step
        assert CommandSchedule.coerce(expert.command).at(t)[3:] == pytest.approx(trot[3:])
    assert CommandSchedule.coerce(stepped.command).at(12.0)[4] < 0.6 * trot[4]  # the crawl's
    assert expert.commanded_speed_mps(25.0) == stepped.commanded_speed_mps(25.0)
    for category in CATEGORIES:
        if category.key != "stepped-labels":
            assert category.for_controller("expert") is category


def test_the_turns_draw_lateral_and_yaw_segments_in_the_datasets_ranges():
    draws = [turns_command(0.45, 1.0, seed) for seed in range(30)]
    assert turns_command(0.45, 1.0, 4) == draws[4]
    for command in draws:
        CommandSchedule.coerce(command)  # a valid schedule
        assert [k["t"] for k in command] == [0.0, 3.0, 8.0, 10.0, 14.0, 18.0]
        assert {k["vx"] for k in command} == {0.45}
        vy, yaw = command[1]["vy"], command[3]["yaw_rate"]
        assert LATERAL_MPS[0] <= abs(vy) <= LATERAL_MPS[1]
        assert YAW_RATE_RPS[0] <= abs(yaw) <= YAW_RATE_RPS[1]
        assert command[4]["yaw_rate"] == -yaw and command[5]["yaw_rate"] == 0.0
    assert {np.sign(c[1]["vy"]) for c in draws} == {-1.0, 1.0}


def episode(seed, **fields):
    base = dict(seed=seed, success=True, fell=False, termination_reason="timeout", seconds=10.0,
                distance_m=4.0, max_height_m=0.0, mean_speed_mps=0.4, commanded_speed_mps=0.5,
                tracking_rmse_rad=0.02, swing_heights_m=[0.1], swing_lengths_m=[0.2],
                torque_clipped=1, qp_failures=0, edge_clearances_m=[], duty_factors=[0.5] * 4,
                phase_lags=[0.0, 0.5, 0.5, 0.0], policy_ms_per_tick=1.0, lateral_m=0.4)
    return EpisodeResult(**{**base, **fields})


RESULTS = [episode(0), episode(1, lateral_m=-0.2, mean_speed_mps=0.2, torque_clipped=3),
           episode(2, success=False, fell=True, termination_reason="tilt", distance_m=0.1)]


def test_a_row_has_drift_speed_ratio_and_the_sweeps_numbers():
    turns, straight = (dataclasses.replace(c, episodes=3) for c in suite(
        "test", ["straight-10m", "flat-turns"]))
    row = straight.row(RESULTS)
    assert row["key"] == "straight-10m" and row["seeds"] == [0, 1, 2]
    assert row["success_rate"] == pytest.approx(2 / 3) and row["falls"]["tilt"] == 1
    assert row["lateral_drift_per_m"] == pytest.approx((0.1 + 0.05) / 2)  # the fall too short
    assert row["commanded_speed_mps"] == 0.5
    assert row["speed_ratio"] == pytest.approx(np.mean([0.4, 0.2, 0.4]) / 0.5)
    assert [(e["seed"], e["distance_m"], e["lateral_m"]) for e in row["by_seed"]] == [
        (0, 4.0, 0.4), (1, 4.0, -0.2), (2, 0.1, 0.4)]
    assert row["torque_limit_hits"] == 5
    other = turns.row(RESULTS)
    assert other["lateral_drift_per_m"] is None and other["speed_ratio"] is None
    stepped = dataclasses.replace(suite("test", ["stepped-labels"])[0], episodes=1)
    assert stepped.row([episode(0, seconds=7.5)])["commanded_speed_mps"] == pytest.approx(
        (0.3 * 5 + 0.2375 * 2.5) / 7.5)


def test_ratios_divide_the_meaningful_numbers_and_the_table_shows_them():
    (category,) = (dataclasses.replace(c, episodes=3) for c in suite("test", ["straight-10m"]))
    expert, gaitor = category.row(RESULTS[:2]), category.row(RESULTS)
    ratio = ratio_row(gaitor, expert)
    assert ratio["success_rate"] == pytest.approx(2 / 3)
    assert ratio["torque_limit_hits"] == pytest.approx(5 / 4)
    assert ratio["qp_failures"] == 1.0  # 0 of 0
    assert ratio_row({"tracking_rmse_rad": float("nan")}, expert)["tracking_rmse_rad"] is None
    assert ratio_row({"lateral_drift_per_m": 0.1}, {"lateral_drift_per_m": None})[
        "lateral_drift_per_m"] is None
    report = {"categories": ["straight-10m", "pace-0.1"], "ratio_label": "gaitor / expert",
              "controllers": {"expert": {"straight-10m": expert},
                              "gaitor": {"straight-10m": gaitor}},
              "ratios": {"straight-10m": ratio}}
    lines = suite_markdown(report).splitlines()
    assert len(lines) == 2 + 3  # header, rule; expert, gaitor, the ratio (pace-0.1 unfinished)
    assert lines[0].startswith("| category | controller | success |") and "drift" in lines[0]
    assert lines[2].startswith("| trot 0.5 m/s, flat 10 m | expert | 100 % of 2 |")
    assert "| 7.5 |" in lines[2]  # drift [cm/m]: (10 + 5) / 2
    assert lines[4].startswith("|  | gaitor / expert | 0.67 |  |  | ")


class _Stand:
    """Holds the nominal stance (the zero action)."""

    def predict(self, obs, **kwargs):
        return np.zeros(36), None


@pytest.mark.slow
def test_a_category_runs_its_own_seeds_terrain_and_length():
    (shape,) = (dataclasses.replace(c, episodes=2, seconds=0.1)
                for c in suite("validation", ["shape-long"]))
    (row,) = run_sweep(lambda gait: _Stand, [shape], None)
    assert [e["seed"] for e in row["by_seed"]] == [1000, 1001] == row["seeds"]
    assert [e["max_height_cm"] for e in row["by_seed"]] == [12.5, 12.5]  # the long pallets
    assert [e["seconds"] for e in row["by_seed"]] == [0.1, 0.1] and row["episodes"] == 2
    assert row["lateral_drift_per_m"] is None  # standing: under 0.5 m forward
    with pytest.raises(ValueError, match="Category"):
        Category("shapes", "trot", 0.45, key="x", terrain_source="shape", shape="stairs")
    with pytest.raises(ValueError, match="episodes"):
        Category("courses", "trot", 0.45, key="x", episodes=0)


class _Recorder(_Stand):
    """Stands, and keeps the command it is given at every tick."""

    def __init__(self):
        self.commands = []

    def predict(self, obs, **kwargs):
        self.commands.append(np.array(obs["command"]))
        return super().predict(obs, **kwargs)


@pytest.mark.slow
def test_each_seed_of_the_turns_gets_its_own_commands():
    (turns,) = (dataclasses.replace(c, episodes=2, seconds=3.1)
                for c in suite("validation", ["flat-turns"]))
    recorder = _Recorder()
    (row,) = run_sweep(lambda gait: lambda: recorder, [turns], None)
    assert row["seeds"] == [1000, 1001] and row["success_rate"] == 1.0  # standing: no fall
    assert turns_command(0.45, 1.0, 1000)[1]["vy"] != turns_command(0.45, 1.0, 1001)[1]["vy"]
    ticks = len(recorder.commands) // 2
    assert ticks == 1240  # 3.1 s at 400 Hz per episode
    for k, seed in enumerate((1000, 1001)):
        vy = turns_command(0.45, 1.0, seed)[1]["vy"]
        assert recorder.commands[k * ticks + 1100][1] == 0.0  # straight before 3 s
        assert recorder.commands[k * ticks + 1220][1] == pytest.approx(vy)  # the lateral step
