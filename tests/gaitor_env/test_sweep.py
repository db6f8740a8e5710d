"""The robustness sweep's parts: seeded lateral pushes, the lighter base, the conditions, the
table (tests/gaitor/test_sweep_cli.py runs the command line)."""

import math

import mujoco
import numpy as np
import pytest

from gaitor_env.constants import BASE_LINK
from gaitor_env.pushes import LateralPushes, PushPlayer
from gaitor_env.sweep import (
    FALL_CAUSES,
    SWEEP_FRICTIONS,
    Condition,
    robustness_conditions,
    sweep_markdown,
    sweep_row,
)


def test_push_plan_is_seeded_lateral_and_spaced_as_configured():
    pushes = LateralPushes(80.0, seconds=0.2, first_s=(1.0, 3.0), interval_s=(2.0, 4.0))
    heading = 0.3
    plan = pushes.plan(7, 30.0, heading)
    assert plan == pushes.plan(7, 30.0, heading)  # the same seed, the same plan
    assert plan != pushes.plan(8, 30.0, heading)
    times = np.array([p["t"] for p in plan])
    assert 1.0 <= times[0] <= 3.0
    assert np.all((np.diff(times) >= 2.0 - 1e-9) & (np.diff(times) <= 4.0 + 1e-9))
    assert times[-1] < 29.0  # none in the episode's last second
    assert len(plan) >= 6  # 30 s at one push every 2-4 s after the first 1-3 s
    forward = np.array([math.cos(heading), math.sin(heading)])
    for push in plan:
        force = np.array(push["force"])
        assert np.linalg.norm(force) == pytest.approx(80.0, abs=1e-2)
        assert abs(force @ forward) < 1e-2  # across the heading
        assert push["seconds"] == 0.2
    sides = {np.sign(forward[0] * p["force"][1] - forward[1] * p["force"][0]) for p in plan}
    assert sides == {-1.0, 1.0}  # to the left and to the right


def test_a_short_episode_has_no_pushes():
    assert LateralPushes(50.0, first_s=(1.0, 1.0)).plan(0, 1.9, 0.0) == []
    assert len(LateralPushes(50.0, first_s=(1.0, 1.0)).plan(0, 2.1, 0.0)) == 1


@pytest.mark.parametrize("kwargs, field", [
    ({"force_n": -1.0}, "force_n"), ({"force_n": float("nan")}, "force_n"),
    ({"force_n": 50.0, "seconds": 0.0}, "seconds"),
    ({"force_n": 50.0, "interval_s": (0.0, 1.0)}, "interval_s"),
    ({"force_n": 50.0, "first_s": (3.0, 1.0)}, "first_s")])
def test_bad_push_settings_are_refused_by_name(kwargs, field):
    with pytest.raises(ValueError, match=field):
        LateralPushes(**kwargs)


class _PushRecorder:
    def __init__(self):
        self.unwrapped, self.calls = self, []

    def push(self, force, seconds):
        self.calls.append((list(force), seconds))


def test_push_player_starts_each_push_at_its_tick():
    env, plan = _PushRecorder(), [{"t": 0.5, "force": [0.0, 10.0], "seconds": 0.2},
                                  {"t": 0.0125, "force": [0.0, -5.0], "seconds": 0.1}]
    player, started = PushPlayer(plan), []
    for tick in range(400):
        before = len(env.calls)
        player.tick(env, tick)
        if len(env.calls) > before:
            started.append(tick)
    assert started == [5, 200]  # 0.0125 s and 0.5 s at 400 Hz, in time order
    assert env.calls == [([0.0, -5.0], 0.1), ([0.0, 10.0], 0.2)]
    assert player.count == 2


class _Stand:
    """Holds the nominal stance (the zero action)."""

    def predict(self, obs, **kwargs):
        return np.zeros(36), None


def test_a_pushed_standing_robot_moves_the_way_it_is_pushed(make_env):
    from gaitor_env.evaluation import run_episode

    env = make_env()
    pushes = LateralPushes(150.0, first_s=(0.2, 0.2), interval_s=(10.0, 10.0))
    plan = pushes.plan(0, 1.5, 0.0)  # flat ground starts facing +x
    assert len(plan) == 1
    _, pushed = run_episode(env, _Stand(), 0, max_seconds=1.5, pushes=pushes)
    _, still = run_episode(env, _Stand(), 0, max_seconds=1.5)
    dy = pushed.array("base_pos")[:, 1] - still.array("base_pos")[:, 1]
    assert np.all(dy[:80] == 0)  # nothing before the push at 0.2 s
    assert np.sign(plan[0]["force"][1]) * dy[-1] > 0.005  # then sideways, the push's way


@pytest.mark.parametrize("added", [-5.0, 5.0])
def test_the_payload_changes_the_robot_mass_by_its_amount(make_env, added):
    nominal, loaded = make_env(), make_env(added_base_mass_kg=added)
    m0, m1 = nominal.scene.model, loaded.scene.model
    assert m1.body_mass.sum() - m0.body_mass.sum() == pytest.approx(added, abs=1e-9)
    base = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, BASE_LINK)
    if added < 0:  # the lighter base keeps its centre of mass and scales its inertia
        np.testing.assert_allclose(m1.body_ipos[base], m0.body_ipos[base], atol=1e-12)
        scale = m1.body_mass[base] / m0.body_mass[base]
        np.testing.assert_allclose(m1.body_inertia[base], scale * m0.body_inertia[base],
                                   rtol=1e-5)  # the compiler bounds each part


def test_a_base_lighter_than_its_minimum_is_refused(make_env):
    with pytest.raises(ValueError, match="added_base_mass_kg"):
        make_env(added_base_mass_kg=-10.0 - 1e-9)
    with pytest.raises(ValueError, match="at least"):
        _lighter_than_minimum()


def _lighter_than_minimum():
    from gaitor_env import scene

    saved = scene.MIN_BASE_MASS_KG
    scene.MIN_BASE_MASS_KG = 25.0  # the base weighs 26.4 kg: 5 kg less leaves 21.4
    try:
        from gaitor_env.config import EnvConfig
        from gaitor_env.terrain import TerrainSpec

        scene.Scene(EnvConfig(added_base_mass_kg=-5.0), TerrainSpec.flat())
    finally:
        scene.MIN_BASE_MASS_KG = saved


def test_the_default_sweep_has_every_cell_of_the_issue_once():
    cells = robustness_conditions()
    assert len(cells) == 6 + 2 * (5 + 3 + 2) - 1  # crawl's 0.15 m/s on friction 1 once
    assert len({c.name for c in cells}) == len(cells)
    trot = [c for c in cells if c.gait == "trot"]
    assert sorted(c.speed_mps for c in trot if c.group == "speed") == [0.3, 0.45, 0.6]
    assert tuple(c.friction for c in trot if c.group == "friction") == SWEEP_FRICTIONS
    assert {c.speed_mps for c in trot if c.group != "speed"} == {0.5}
    crawl = [c for c in cells if c.gait == "crawl"]
    assert sorted(c.speed_mps for c in crawl if c.group == "speed") == [0.1, 0.15, 0.2]
    assert [c.friction for c in crawl if c.group == "friction"] == [0.4, 0.5, 0.7, 1.2]
    pushed = [c for c in cells if c.group == "push"]
    assert {c.push_n for c in pushed} == {50.0, 100.0}
    assert all(c.pushes.force_n == c.push_n and c.pushes.seconds == 0.2 for c in pushed)


def test_a_condition_sets_the_env_and_command_it_names():
    c = Condition("friction", "crawl", 0.15, friction=0.4, added_mass_kg=5.0)
    assert c.name == "crawl 0.15 m/s, friction 0.4, payload +5 kg"
    assert c.command == {"vx": 0.15, "gait": 0.0}
    assert c.env_kwargs["random_course"].friction == 0.4
    assert c.env_kwargs["added_base_mass_kg"] == 5.0
    assert c.pushes is None
    with pytest.raises(ValueError, match="speed"):
        Condition("speed", "trot", 0.0)
    with pytest.raises(ValueError, match="unknown gait"):
        Condition("speed", "gallop", 0.5)


def _summary(episodes):
    return {"episodes": episodes, "success_rate": np.mean([e["success"] for e in episodes]),
            "tracking_rmse_rad": 0.05, "mean_speed_mps": 0.4, "torque_limit_hits": 3,
            "qp_failures": 7}


def test_a_row_counts_falls_by_cause_and_timeouts():
    episodes = [{"seed": 0, "success": True, "fell": False, "termination_reason": ""},
                {"seed": 1, "success": False, "fell": True, "termination_reason": "tilt"},
                {"seed": 2, "success": False, "fell": True, "termination_reason": "tilt"},
                {"seed": 3, "success": False, "fell": True, "termination_reason": "base_low"},
                {"seed": 4, "success": False, "fell": False, "termination_reason": "timeout"}]
    row = sweep_row(Condition("push", "trot", 0.5, push_n=50.0), _summary(episodes))
    assert row["falls"] == {"base_low": 1, "tilt": 2, "body_contact": 0, "diverged": 0}
    assert tuple(row["falls"]) == FALL_CAUSES
    assert row["timeouts"] == 1
    assert row["failed_seeds"] == [1, 2, 3, 4]
    assert row["success_rate"] == pytest.approx(0.2)
    assert row["condition"] == "trot 0.5 m/s, pushes 50 N" and row["push_n"] == 50.0
    table = sweep_markdown({"expert": [row], "gaitor": [row]})
    lines = table.splitlines()
    assert len(lines) == 2 + 2  # header, rule, one row per controller
    assert lines[2].startswith("| trot 0.5 m/s, pushes 50 N | expert | 20 % of 5 "
                               "| 1 / 2 / 0 / 0 | 1 |")
    assert lines[3].startswith("|  | gaitor | 20 % of 5 |")
