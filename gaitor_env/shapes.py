"""Hand-made course shapes that the random generator (:class:`~gaitor_env.terrain.
RandomCourseConfig`) rarely or never draws, each family's parameters drawn from a seed.

Families (:data:`SHAPE_FAMILIES`), the robot starting at the origin facing +x on flat ground:

- ``"long"``: one pallet at the height limit (12.5 cm) and 2.5-4 m long (the generator's
  pallets are at most 2 m long), turned at most 0.1 rad.
- ``"turned"``: one or two pallets, 5-12.5 cm high, turned 0.25-0.5 rad either way (the
  generator's at most 0.2 rad), with flat ground between them.
- ``"step_up"``: two pallets side by side along x, touching, the second 4-5.5 cm higher than
  the first (a pallet-to-pallet climb).
- ``"step_down"``: two touching pallets, the first 10-12.5 cm high and the second 2-5 cm, then
  the ground (a pallet-to-pallet descent).

:func:`shape_course` draws a family's course from a seed alone (NumPy's ``default_rng`` of the
family and the seed), so the same seed gives the same course and disjoint seeds give
different ones. The suite's validation and test parts use disjoint seeds.
"""

from __future__ import annotations

import math

import numpy as np

from gaitor_env.terrain import MAX_PALLET_HEIGHT_M, Pallet, RandomCourseConfig, TerrainSpec

SHAPE_FAMILIES = ("long", "turned", "step_up", "step_down")
"""The hand-made shape families, in the suite's order."""
LONG_LENGTH_M = (2.5, 4.0)
"""[m] length along x of the ``"long"`` pallet."""
LONG_MAX_YAW_RAD = 0.1
TURNED_YAW_RAD = (0.25, 0.5)
"""[rad] |yaw| of the ``"turned"`` pallets."""
TURNED_HEIGHT_M = (0.05, MAX_PALLET_HEIGHT_M)
STEP_UP_FIRST_M = (0.03, 0.07)
"""[m] height of a ``"step_up"``'s first pallet."""
STEP_UP_RISE_M = (0.04, 0.055)
"""[m] how much higher a ``"step_up"``'s second pallet is."""
STEP_DOWN_FIRST_M = (0.10, MAX_PALLET_HEIGHT_M)
STEP_DOWN_SECOND_M = (0.02, 0.05)
STEP_LENGTH_M = (0.8, 1.6)
"""[m] length of each pallet of a two-pallet step."""
_SHAPE_STREAM = 0x5AFE  # keeps these draws apart from any other default_rng(seed) stream
_GENERATOR = RandomCourseConfig()  # the generator's widths, offsets, first edge, gaps, margin


def shape_course(family: str, seed: int) -> TerrainSpec:
    """The ``family`` course of ``seed`` (see the module docstring), friction 1.

    Raises:
        ValueError: on an unknown family or a negative or non-integer seed.
    """
    if family not in SHAPE_FAMILIES:
        raise ValueError(f"unknown shape family {family!r}; choose one of {list(SHAPE_FAMILIES)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng([_SHAPE_STREAM, SHAPE_FAMILIES.index(family), int(seed)])
    pallets = _BUILDERS[family](rng, float(rng.uniform(*_GENERATOR.first_edge_m)))
    goal = max(p.x_extent()[1] for p in pallets) + _GENERATOR.goal_margin_m
    return TerrainSpec(pallets=tuple(pallets), goal_x=goal)


def shape_course_dict(family: str, seed: int) -> dict:
    """:func:`shape_course` as its JSON dict (what an episode's ``terrain`` option takes)."""
    return shape_course(family, seed).to_dict()


def _pallet(rng: np.random.Generator, near_x: float, length: float, height: float,
            yaw: float = 0.0) -> Pallet:
    """A pallet whose footprint's nearest x is ``near_x`` [m], its width and lateral offset
    drawn from the generator's ranges."""
    width = float(rng.uniform(*_GENERATOR.width_m))
    half_x = abs(math.cos(yaw)) * length / 2 + abs(math.sin(yaw)) * width / 2
    offset = float(rng.uniform(-1, 1) * _GENERATOR.lateral_offset_m)
    return Pallet(center=(near_x + half_x, offset), size=(float(length), width),
                  height=float(height), yaw=float(yaw))


def _long(rng: np.random.Generator, edge: float) -> list[Pallet]:
    length = float(rng.uniform(*LONG_LENGTH_M))
    yaw = float(rng.uniform(-LONG_MAX_YAW_RAD, LONG_MAX_YAW_RAD))
    return [_pallet(rng, edge, length, MAX_PALLET_HEIGHT_M, yaw)]


def _turned(rng: np.random.Generator, edge: float) -> list[Pallet]:
    pallets = []
    for _ in range(int(rng.integers(1, 3))):
        yaw = float(rng.choice([-1.0, 1.0]) * rng.uniform(*TURNED_YAW_RAD))
        pallet = _pallet(rng, edge, float(rng.uniform(*STEP_LENGTH_M)),
                         float(rng.uniform(*TURNED_HEIGHT_M)), yaw)
        pallets.append(pallet)
        edge = pallet.x_extent()[1] + float(rng.uniform(*_GENERATOR.gap_m))
    return pallets


def _touching(rng: np.random.Generator, edge: float, heights: tuple[float, float]) -> \
        list[Pallet]:
    """Two unturned pallets, the second's near edge on the first's far edge."""
    first = _pallet(rng, edge, float(rng.uniform(*STEP_LENGTH_M)), heights[0])
    second = _pallet(rng, first.x_extent()[1], float(rng.uniform(*STEP_LENGTH_M)), heights[1])
    return [first, second]


def _step_up(rng: np.random.Generator, edge: float) -> list[Pallet]:
    low = float(rng.uniform(*STEP_UP_FIRST_M))
    rise = float(rng.uniform(*STEP_UP_RISE_M))
    return _touching(rng, edge, (low, min(low + rise, MAX_PALLET_HEIGHT_M)))


def _step_down(rng: np.random.Generator, edge: float) -> list[Pallet]:
    high = float(rng.uniform(*STEP_DOWN_FIRST_M))
    return _touching(rng, edge, (high, float(rng.uniform(*STEP_DOWN_SECOND_M))))


_BUILDERS = {"long": _long, "turned": _turned, "step_up": _step_up, "step_down": _step_down}

__all__ = ["SHAPE_FAMILIES", "shape_course", "shape_course_dict"]
