import numpy as np

from expert.foothold_schedule import FootholdRules, FootholdScheduler
from expert.footstep import FootstepState
from expert.gait_timing import GaitTiming
from expert.gaits import TROT
from expert.legs import LegStates
from expert.swing import SwingConfig
from gaitor_env.state import RobotState

FEET = np.array([[0.45, 0.3, 0.03], [-0.45, 0.3, 0.03], [0.45, -0.3, 0.03], [-0.45, -0.3, 0.03]])


class FixedPlanner:
    def __init__(self, plan):
        self.plan_out, self.calls = plan, []

    def plan(self, state, command, height_at):
        self.calls.append((state, command))
        return self.plan_out.copy()


class FlatMap:
    def __call__(self, xy):
        return self.height_at(xy)

    def height_at(self, xy):
        return np.zeros(xy.shape[:-1])


def scheduler(planner=None):
    rules = FootholdRules(replan_ticks=8, freeze_progress=0.7, height_lock_progress=0.4,
                          height_lock_tol_m=0.02)
    return FootholdScheduler(planner or FixedPlanner(FEET), rules)


def swinging_legs(progress):
    legs = LegStates(early_touchdown_progress=0.55, foot_radius_m=0.03, swing=SwingConfig())
    legs.reset(FEET)
    legs.update(GaitTiming(TROT, 0.0, 0.5, 1.0, 0.4, np.zeros(4, dtype=bool)),
                np.zeros(4, dtype=bool), FEET)
    legs.progress[:] = progress
    return legs


def test_due_every_eighth_tick_and_at_every_lift_off():
    part = scheduler()
    none, one = np.zeros(4, dtype=bool), np.array([False, True, False, False])
    due = [part.tick(none) for _ in range(24)]
    assert [k + 1 for k, d in enumerate(due) if d] == [8, 16, 24]
    assert part.tick(one)
    part.reset()
    assert part.ticks == 0 and not part.tick(none)


def test_freeze_and_height_lock_decide_which_footholds_move():
    part = scheduler()
    legs = swinging_legs([0.3, 0.5, 0.5, 0.8])
    plan = FEET + [[0.1, 0, 0.05], [0.1, 0, 0.05], [0.1, 0, 0.01], [0.1, 0, 0.0]]
    # LF before the lock moves; LH after it would change height by 5 cm: locked; RF keeps
    # the height within 2 cm: moves; RH is frozen.
    np.testing.assert_array_equal(part.movable(plan, legs), [True, False, True, False])
    legs.swinging[:] = False
    np.testing.assert_array_equal(part.movable(plan, legs), [True] * 4)  # stance legs move


def test_replan_takes_the_movable_footholds_of_the_planner():
    plan = FEET + [0.2, 0.0, 0.0]
    planner = FixedPlanner(plan)
    part, legs = scheduler(planner), swinging_legs([0.1, 0.1, 0.9, 0.9])
    command = np.array([0.5, 0, 0, 1, 2])
    robot = RobotState(np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3),
                       np.zeros(12), np.zeros(12))
    state = FootstepState(robot, 0.0, FEET, TROT, 0.0, 0.5, 0.03, TROT.base_height_m)
    part.replan(state, command, FlatMap(), legs)
    assert planner.calls[0][0] is state and planner.calls[0][1] is command
    np.testing.assert_array_equal(legs.footholds[:2], plan[:2])
    np.testing.assert_array_equal(legs.footholds[2:], FEET[2:])
    np.testing.assert_allclose(legs.apex[:2], [0.115, 0.115])  # TROT's 8.5 cm over the ends
