"""Pallet courses: a plain, JSON-serialisable description and its exact geometry.

The JSON form, in metres and radians, world frame, robot starting at ``start`` facing +x::

    {"pallets": [{"center": [x, y], "size": [length_x, width_y], "height": h, "yaw": rad}],
     "friction": mu, "goal_x": x, "start": [x, y, yaw]}

Pallets stand on the ground (ground height 0), ``0 < height <= 0.125``; ``yaw`` defaults to 0,
``friction`` to 1.0 and ``start`` to ``[0, 0, 0]``. Footprints may touch but not overlap, and
the robot starts on flat ground. A course has at most ``MAX_PALLETS`` pallets and its file
at most ``MAX_COURSE_FILE_BYTES`` bytes.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from gaitor_env.footprints import close_pairs, footprints_overlap

MAX_PALLET_HEIGHT_M = 0.125
MAX_PALLETS = 1000  # far beyond any walkable course; bounds the checks and the MuJoCo model
MAX_COURSE_FILE_BYTES = 1 << 20  # 1 MiB: a MAX_PALLETS course as to_json writes it is ~0.25 MiB
START_FOOTPRINT_HALF_M = (0.6, 0.4)  # half length / width of the robot's stance footprint [m]
_SKIP_MARGIN_M = 1e-6  # a box this close to a query point is tested point by point


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{field} must be a finite number, got {value!r}")
    return float(value)


def _vector(value: Any, n: int, field: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != n:
        raise ValueError(f"{field} must be a list of {n} numbers, got {value!r}")
    return tuple(_number(v, f"{field}[{i}]") for i, v in enumerate(value))


def _check_keys(data: Any, allowed: set[str], required: set[str], where: str) -> None:
    if not isinstance(data, dict):
        raise ValueError(f"{where} must be a JSON object, got {type(data).__name__}")
    unknown = set(data) - allowed
    if unknown:
        raise ValueError(f"{where} has unknown key(s) {sorted(unknown)}; "
                         f"allowed: {sorted(allowed)}")
    missing = required - set(data)
    if missing:
        raise ValueError(f"{where} is missing key(s) {sorted(missing)}")


@dataclasses.dataclass(frozen=True)
class Pallet:
    """A box standing on the ground."""

    center: tuple[float, float]  # [m], world frame
    size: tuple[float, float]  # (length along its x, width along its y) [m]
    height: float  # [m]
    yaw: float = 0.0  # [rad] about world z

    def corners(self) -> np.ndarray:
        """(4, 2) [m] footprint corners in the world frame, counter-clockwise (read-only)."""
        return self._corners

    @functools.cached_property
    def _corners(self) -> np.ndarray:
        hx, hy = self.size[0] / 2, self.size[1] / 2
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        corners = local @ np.array([[c, s], [-s, c]]) + np.asarray(self.center)
        corners.setflags(write=False)
        return corners

    def x_extent(self) -> tuple[float, float]:
        """(min x, max x) [m] of the footprint."""
        xs = self.corners()[:, 0]
        return float(xs.min()), float(xs.max())

    def to_dict(self) -> dict:
        return {"center": list(self.center), "size": list(self.size), "height": self.height,
                "yaw": self.yaw}

    @classmethod
    def from_dict(cls, data: Any, where: str = "pallet") -> Pallet:
        _check_keys(data, {"center", "size", "height", "yaw"}, {"center", "size", "height"}, where)
        return cls(center=_vector(data["center"], 2, f"{where}.center"),
                   size=_vector(data["size"], 2, f"{where}.size"),
                   height=_number(data["height"], f"{where}.height"),
                   yaw=_number(data.get("yaw", 0.0), f"{where}.yaw"))


def _check_count(count: int) -> None:
    if count > MAX_PALLETS:
        raise ValueError(f"a course has at most {MAX_PALLETS} pallets (MAX_PALLETS), got {count}")


def _misses(px: float, py: float, hx: float, hy: float, cos: float, sin: float,
            extent: tuple[float, float]) -> bool:
    """Whether no point ``(cos lx - sin ly + px, sin lx + cos ly + py)`` with ``|lx|, |ly|``
    within ``extent`` [m] can lie on the box ``|x| <= hx, |y| <= hy`` [m], with a margin far
    beyond rounding: skipping such a box changes no height."""
    ex, ey = extent
    reach_x = abs(cos) * ex + abs(sin) * ey + _SKIP_MARGIN_M
    reach_y = abs(sin) * ex + abs(cos) * ey + _SKIP_MARGIN_M
    return abs(px) > hx + reach_x or abs(py) > hy + reach_y


@dataclasses.dataclass(frozen=True)
class TerrainSpec:
    """A pallet course: pallets, ground friction, goal line and start pose.

    Raises:
        ValueError: on construction, naming the field and the bad value, when the course is
            not valid (height out of range, overlapping pallets, start on a pallet, ...).
    """

    pallets: tuple[Pallet, ...]
    goal_x: float  # [m], success once the base crosses this world x
    friction: float = 1.0  # sliding friction of the ground and the pallets
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # (x [m], y [m], yaw [rad]) of the base

    def __post_init__(self) -> None:
        object.__setattr__(self, "pallets", tuple(self.pallets))
        _check_count(len(self.pallets))
        object.__setattr__(self, "start", _vector(self.start, 3, "start"))
        _number(self.goal_x, "goal_x")
        if _number(self.friction, "friction") <= 0:
            raise ValueError(f"friction must be > 0, got {self.friction}")
        for i, pallet in enumerate(self.pallets):
            self._check_pallet(i, pallet)
        footprints = [p.corners() for p in self.pallets]
        for i, j in close_pairs(footprints):
            if footprints_overlap(footprints[i], footprints[j]):
                raise ValueError(f"pallets[{i}] and pallets[{j}] overlap; footprints may "
                                 "touch but not overlap")
        self._check_start(footprints)
        if self.goal_x <= self.start[0]:
            raise ValueError(f"goal_x must lie ahead of start x={self.start[0]}, got {self.goal_x}")

    @staticmethod
    def _check_pallet(i: int, pallet: Pallet) -> None:
        if not isinstance(pallet, Pallet):
            raise ValueError(f"pallets[{i}] must be a Pallet, got {type(pallet).__name__}")
        if not 0 < pallet.height <= MAX_PALLET_HEIGHT_M:
            raise ValueError(f"pallets[{i}].height must be in (0, {MAX_PALLET_HEIGHT_M}] m, "
                             f"got {pallet.height}")
        if min(pallet.size) <= 0:
            raise ValueError(f"pallets[{i}].size must be positive, got {list(pallet.size)}")

    def _check_start(self, footprints: list[np.ndarray]) -> None:
        x, y, yaw = self.start
        robot = Pallet(center=(x, y), size=(2 * START_FOOTPRINT_HALF_M[0],
                                            2 * START_FOOTPRINT_HALF_M[1]), height=0.01, yaw=yaw)
        for i, footprint in enumerate(footprints):
            if footprints_overlap(robot.corners(), footprint):
                raise ValueError(f"start {list(self.start)} puts the robot on pallets[{i}]; the "
                                 "robot starts on flat ground")

    # --- JSON -----------------------------------------------------------------------------

    def to_dict(self) -> dict:
        return {"pallets": [p.to_dict() for p in self.pallets], "friction": self.friction,
                "goal_x": self.goal_x, "start": list(self.start)}

    def to_json(self, path: str | Path | None = None) -> str:
        """The course as JSON text; also written to ``path`` when given."""
        text = json.dumps(self.to_dict(), indent=2)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_dict(cls, data: Any) -> TerrainSpec:
        _check_keys(data, {"pallets", "friction", "goal_x", "start"}, {"pallets", "goal_x"},
                    "terrain")
        if not isinstance(data["pallets"], list):
            raise ValueError(f"pallets must be a list, got {data['pallets']!r}")
        _check_count(len(data["pallets"]))
        pallets = tuple(Pallet.from_dict(p, f"pallets[{i}]") for i, p in enumerate(data["pallets"]))
        return cls(pallets=pallets, goal_x=_number(data["goal_x"], "goal_x"),
                   friction=_number(data.get("friction", 1.0), "friction"),
                   start=_vector(data.get("start", [0.0, 0.0, 0.0]), 3, "start"))

    @classmethod
    def from_json(cls, path: str | Path) -> TerrainSpec:
        """Read a course file.

        Raises:
            FileNotFoundError: if there is no such file.
            ValueError: if it is not valid JSON or not a valid course.
        """
        path = Path(path)
        if path.is_dir():
            raise IsADirectoryError(f"terrain file {str(path)!r} is a directory; a course JSON "
                                    "file was expected")
        if not path.is_file():
            raise FileNotFoundError(f"terrain file {str(path)!r} does not exist")
        size = path.stat().st_size
        if size > MAX_COURSE_FILE_BYTES:
            raise ValueError(f"terrain file {str(path)!r} has {size} bytes; a course file has at "
                             f"most {MAX_COURSE_FILE_BYTES} (MAX_COURSE_FILE_BYTES)")
        try:
            data = json.loads(path.read_bytes())
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ValueError(f"terrain file {str(path)!r} is not valid JSON: {err}") from err
        return cls.from_dict(data)

    @classmethod
    def coerce(cls, terrain: TerrainSpec | dict | str | Path) -> TerrainSpec:
        """Accept a spec, its dict form or the path of a JSON file."""
        if isinstance(terrain, TerrainSpec):
            return terrain
        if isinstance(terrain, dict):
            return cls.from_dict(terrain)
        if isinstance(terrain, (str, Path)):
            return cls.from_json(terrain)
        raise TypeError("terrain must be a TerrainSpec, a dict, a JSON path or None, got "
                        f"{type(terrain).__name__}")

    @classmethod
    def flat(cls, goal_x: float = 100.0, friction: float = 1.0) -> TerrainSpec:
        """Flat ground with a distant goal line."""
        return cls(pallets=(), goal_x=goal_x, friction=friction)

    @classmethod
    def random(cls, rng: np.random.Generator, **overrides: Any) -> TerrainSpec:
        """A random course of 1-4 pallets ahead of the robot (see :class:`RandomCourseConfig`)."""
        return RandomCourseConfig(**overrides).sample(rng)

    # --- geometry -------------------------------------------------------------------------

    @functools.cached_property
    def _arrays(self) -> tuple[np.ndarray, ...]:
        p = self.pallets
        centers = np.array([q.center for q in p], dtype=float).reshape(-1, 2)  # (P, 2) [m]
        half = np.array([q.size for q in p], dtype=float).reshape(-1, 2) / 2  # (P, 2) [m]
        yaw = np.array([q.yaw for q in p], dtype=float)  # (P,)
        heights = np.array([q.height for q in p], dtype=float)  # (P,) [m]
        return centers, half, np.cos(yaw), np.sin(yaw), heights

    def _local(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Absolute pallet-frame coordinates (P, ...) of world points (..., 2)."""
        centers, half, cos, sin, _ = self._arrays
        xy = np.asarray(xy, dtype=float)
        shape = (-1,) + (1,) * (xy.ndim - 1)
        dx = xy[..., 0] - centers[:, 0].reshape(shape)
        dy = xy[..., 1] - centers[:, 1].reshape(shape)
        lx = np.abs(cos.reshape(shape) * dx + sin.reshape(shape) * dy)
        ly = np.abs(-sin.reshape(shape) * dx + cos.reshape(shape) * dy)
        return lx - half[:, 0].reshape(shape), ly - half[:, 1].reshape(shape)

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Exact terrain height [m] at world points ``xy`` (..., 2); ground is 0."""
        xy = np.asarray(xy, dtype=float)
        if not self.pallets:
            return np.zeros(xy.shape[:-1])
        if xy.shape == (2,):  # one point, as the env asks every tick
            return np.asarray(self.height_at_point(float(xy[0]), float(xy[1])))
        ox, oy = self._local(xy)
        heights = self._arrays[4].reshape((-1,) + (1,) * (xy.ndim - 1))
        inside = (ox <= 0) & (oy <= 0)
        return np.max(np.where(inside, heights, 0.0), axis=0)

    @functools.cached_property
    def _boxes(self) -> tuple[tuple[float, ...], ...]:
        """Per pallet: centre x, y [m], half length, half width [m], cos and sin of its yaw,
        its half diagonal [m] and its height [m]."""
        return tuple((p.center[0], p.center[1], p.size[0] / 2, p.size[1] / 2, math.cos(p.yaw),
                      math.sin(p.yaw), math.hypot(p.size[0] / 2, p.size[1] / 2), p.height)
                     for p in self.pallets)

    def height_at_point(self, x: float, y: float) -> float:
        """Exact terrain height [m] at the world point (``x``, ``y``) [m]: :meth:`height_at`
        of one point, in plain floats with the same arithmetic (the env's per-tick query)."""
        height = 0.0
        for cx, cy, hx, hy, cos, sin, half_diagonal, top in self._boxes:
            dx, dy = x - cx, y - cy
            if math.hypot(dx, dy) > half_diagonal:
                continue
            if abs(cos * dx + sin * dy) <= hx and abs(-sin * dx + cos * dy) <= hy:
                height = max(height, top)
        return height

    def height_at_local(self, local_xy: np.ndarray, origin_xy: np.ndarray, yaw: float,
                        reach: float) -> np.ndarray:
        """Exact heights [m] at world points ``origin + R(yaw) @ local`` for ``local_xy`` (..., 2).

        Same values as :meth:`height_at`, computed pallet by pallet in each pallet's frame and
        skipping pallets farther than ``reach`` (the largest ``|local_xy|``) from the origin.
        """
        lx0, ly0 = local_xy[..., 0], local_xy[..., 1]
        return self._heights_in_frame(lx0, ly0, lx0.shape, origin_xy, yaw, reach)

    def height_at_grid(self, xs: np.ndarray, ys: np.ndarray, origin_xy: np.ndarray, yaw: float,
                       reach: float) -> np.ndarray:
        """(nx, ny) :meth:`height_at_local` of the grid ``local[i, j] = (xs[i], ys[j])`` [m]
        (xs (nx,), ys (ny,)): the same values, each pallet's rotation applied to the grid's
        rows and columns once, and pallets that miss the grid's rectangle skipped (the fast
        path of the height-map sensor)."""
        extent = (max(map(abs, xs.tolist())), max(map(abs, ys.tolist())))
        return self._heights_in_frame(xs[:, None], ys[None, :], (len(xs), len(ys)), origin_xy,
                                      yaw, reach, extent)

    def _heights_in_frame(self, lx0: np.ndarray, ly0: np.ndarray, shape: tuple[int, ...],
                          origin_xy: np.ndarray, yaw: float, reach: float,
                          extent: tuple[float, float] | None = None) -> np.ndarray:
        """Heights [m] at ``origin + R(yaw) @ (lx0, ly0)`` for local x and y arrays [m] that
        broadcast to ``shape``; ``extent``: bounds (max |lx0|, max |ly0|) [m], if known, to
        skip the pallets that no point can reach."""
        heights = np.zeros(shape)
        work = None  # scratch, allocated for the first pallet in reach
        ox, oy = float(origin_xy[0]), float(origin_xy[1])
        for p in self.pallets:
            dx, dy = ox - p.center[0], oy - p.center[1]
            hx, hy = p.size[0] / 2, p.size[1] / 2
            if math.hypot(dx, dy) > reach + math.hypot(hx, hy):
                continue
            cp, sp = math.cos(p.yaw), math.sin(p.yaw)
            rel = yaw - p.yaw
            cr, sr = math.cos(rel), math.sin(rel)
            px, py = cp * dx + sp * dy, -sp * dx + cp * dy
            if extent is not None and _misses(px, py, hx, hy, cr, sr, extent):
                continue
            if work is None:
                work, inside, across = np.empty(shape), np.empty(shape, bool), np.empty(shape, bool)
            # inside: |cr lx0 - sr ly0 + px| <= hx and |sr lx0 + cr ly0 + py| <= hy, in place
            np.subtract(cr * lx0, sr * ly0, out=work)
            work += px
            np.less_equal(np.abs(work, out=work), hx, out=inside)
            np.add(sr * lx0, cr * ly0, out=work)
            work += py
            inside &= np.less_equal(np.abs(work, out=work), hy, out=across)
            np.maximum(heights, p.height, out=heights, where=inside)
        return heights

    def edge_distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance [m] from world points (..., 2) to the nearest pallet edge (inf if none)."""
        xy = np.asarray(xy, dtype=float)
        if not self.pallets:
            return np.full(xy.shape[:-1], np.inf)
        ox, oy = self._local(xy)
        outside = np.hypot(np.maximum(ox, 0), np.maximum(oy, 0))
        inside = -np.maximum(ox, oy)
        return np.min(np.where((ox <= 0) & (oy <= 0), inside, outside), axis=0)

    @property
    def max_height(self) -> float:
        """Height [m] of the highest pallet (0 on flat ground)."""
        return max((p.height for p in self.pallets), default=0.0)


@dataclasses.dataclass(frozen=True)
class RandomCourseConfig:
    """Distribution of :meth:`TerrainSpec.random` courses: pallets placed one after another
    along +x, each either touching the previous one (a step between two pallet heights) or
    separated from it by flat ground (a down-step and an up-step)."""

    num_pallets: tuple[int, int] = (1, 4)  # inclusive range
    height_m: tuple[float, float] = (0.02, MAX_PALLET_HEIGHT_M)
    length_m: tuple[float, float] = (0.6, 2.0)
    width_m: tuple[float, float] = (1.2, 2.0)
    lateral_offset_m: float = 0.15  # |centre y| bound
    max_yaw_rad: float = 0.2
    first_edge_m: tuple[float, float] = (0.9, 1.3)  # x of the first pallet's nearest corner
    touch_probability: float = 0.5
    gap_m: tuple[float, float] = (0.6, 1.2)
    goal_margin_m: float = 0.8  # goal line past the last pallet
    max_course_length_m: float = 9.0  # no pallet ends past this x
    friction: float = 1.0

    def sample(self, rng: np.random.Generator) -> TerrainSpec:
        """Draw one course; all randomness comes from ``rng``."""
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
        count = int(rng.integers(self.num_pallets[0], self.num_pallets[1] + 1))
        cursor = float(rng.uniform(*self.first_edge_m))
        pallets: list[Pallet] = []
        for _ in range(count):
            length, width = rng.uniform(*self.length_m), rng.uniform(*self.width_m)
            yaw = float(rng.uniform(-self.max_yaw_rad, self.max_yaw_rad))
            half_x = abs(math.cos(yaw)) * length / 2 + abs(math.sin(yaw)) * width / 2
            if pallets and cursor + 2 * half_x > self.max_course_length_m:
                break
            pallets.append(Pallet(
                center=(cursor + half_x, float(rng.uniform(-1, 1) * self.lateral_offset_m)),
                size=(float(length), float(width)),
                height=float(rng.uniform(*self.height_m)), yaw=yaw))
            gap = 0.0 if rng.random() < self.touch_probability else rng.uniform(*self.gap_m)
            cursor += 2 * half_x + float(gap)
        goal = max(p.x_extent()[1] for p in pallets) + self.goal_margin_m
        return TerrainSpec(pallets=tuple(pallets), goal_x=goal, friction=self.friction)
