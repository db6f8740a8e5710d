"""The heuristic planner's foothold search on hand-made terrain: the cheapest flat candidate,
within reach, along the direction of travel, at the flatness tolerance, and never the bottom
of a crack when nothing is flat."""

import numpy as np
import pytest

from expert.footstep import HeuristicFootstepPlanner, HeuristicPlannerConfig

NOMINAL = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, -0.5], [3.0, 1.0]])


def flat(points):
    return np.full(points.shape[:-1], 0.3)


def away_from_nominal(candidates):
    """Reach that leaves out a band of +-5 cm across the direction of travel (x)."""
    return np.abs(candidates[..., 0] - NOMINAL[:, None, 0]) > 0.05


def test_on_flat_ground_the_nominal_footholds_are_kept():
    np.testing.assert_allclose(HeuristicFootstepPlanner().flat_nearest(NOMINAL, 0.0, flat),
                               NOMINAL, atol=1e-12)


@pytest.mark.parametrize("direction, step", [(0.0, (0.06, 0.0)), (np.pi / 2, (0.0, 0.06))])
def test_out_of_reach_the_cheapest_reachable_spot_is_ahead(direction, step):
    """Stepping 6 cm ahead costs less than 6 cm behind (behind_cost 1.5)."""
    def reach(candidates):
        axis = 0 if direction == 0.0 else 1
        return np.abs(candidates[..., axis] - NOMINAL[:, None, axis]) > 0.05

    xy = HeuristicFootstepPlanner().flat_nearest(NOMINAL, direction, flat, reach)
    np.testing.assert_allclose(xy, NOMINAL + step, atol=1e-12)


def test_a_disk_that_spans_exactly_the_flatness_tolerance_is_flat():
    """A 2^-7 m step 5 cm ahead of each nominal foothold on ground 0.5 m up: its 7 cm disk
    spans exactly the tolerance (binary fractions: no rounding), which is accepted."""
    def step(points):
        return 0.5 + np.where(points[..., 0] > NOMINAL[:, None, None, 0] + 0.05, 2**-7, 0.0)

    planner = HeuristicFootstepPlanner(HeuristicPlannerConfig(flatness_tol_m=2**-7))
    np.testing.assert_allclose(planner.flat_nearest(NOMINAL, 0.0, step), NOMINAL, atol=1e-12)


def test_where_nothing_is_flat_the_foothold_is_not_the_bottom_of_a_crack():
    """A V-groove (20 % sides) across the direction of travel under each nominal foothold: no
    disk is flat; the groove's bottom spans least (1.4 cm) but is a crack, and so are the
    spots 3 and 6 cm up its side; 9 cm ahead is the cheapest spot that is not."""
    planner = HeuristicFootstepPlanner()

    def groove(points):
        return 0.5 + 0.2 * np.abs(points[..., 0] - NOMINAL[:, None, None, 0])

    np.testing.assert_allclose(planner.flat_nearest(NOMINAL, 0.0, groove),
                               NOMINAL + [0.09, 0.0], atol=1e-12)
    reached = planner.flat_nearest(NOMINAL, 0.0, groove, away_from_nominal)
    np.testing.assert_allclose(reached, NOMINAL + [0.09, 0.0], atol=1e-12)
