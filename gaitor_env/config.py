"""The env's config, :class:`EnvConfig`, and frozen dataclass configs overridden from plain
data (parsed JSON, command-line options)."""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, TypeVar

from gaitor_env import constants as C
from gaitor_env.height_map import HeightMapConfig
from gaitor_env.terrain import MAX_PALLETS, RandomCourseConfig

Config = TypeVar("Config")

# Accepted [low, high] of EnvConfig's number fields: finite, and physically sensible.
ENV_CONFIG_RANGES = {
    "physics_dt_s": (1e-5, 0.01), "control_dt_s": (1e-5, 0.1),
    "kp_nm_per_rad": (0.0, 1e4), "kd_nms_per_rad": (0.0, 1e3),
    "added_base_mass_kg": (-10.0, 200.0), "episode_seconds": (1e-3, 3600.0),
    "min_base_height_m": (0.0, 1.0), "max_tilt_rad": (0.0, math.pi),
    "joint_noise_rad": (0.0, 0.5), "yaw_noise_rad": (0.0, math.pi),
    "settle_seconds": (0.0, 60.0), "start_settle_seconds": (0.0, 60.0),
    "start_height_offset_m": (0.0, 2.0), "contact_force_threshold_n": (0.0, 1e4),
    "reward_tracking_sigma": (1e-3, 10.0),
}
TORQUE_LIMIT_RANGE = (1e-3, 1e4)  # [N·m], when torque_limit_nm is not None
MAX_RENDER_SIZE_PX = 4096
ENV_CONFIG_COUNTS = {"height_map_period_ticks": (1, 1000),
                     "render_width": (1, MAX_RENDER_SIZE_PX),
                     "render_height": (1, MAX_RENDER_SIZE_PX)}
REWARD_TERMS = ("tracking_lin", "tracking_yaw", "alive", "effort", "slip")
# Accepted [low, high] of RandomCourseConfig's fields: a (low, high) pair within the range for
# the tuple fields, one number within it for the others.
RANDOM_COURSE_RANGES = {
    "height_m": (0.0, 1.0), "length_m": (0.05, 100.0), "width_m": (0.05, 100.0),
    "lateral_offset_m": (0.0, 100.0), "max_yaw_rad": (0.0, math.pi),
    "first_edge_m": (0.0, 100.0), "touch_probability": (0.0, 1.0), "gap_m": (0.0, 100.0),
    "goal_margin_m": (0.0, 100.0), "max_course_length_m": (0.1, 1e4), "friction": (1e-3, 10.0),
}


def check_number(value: Any, field: str, low: float, high: float) -> float:
    """``value`` as a float if it is a finite number in [``low``, ``high``].

    Raises:
        ValueError: naming ``field``, the range and the value, otherwise.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or not low <= value <= high:
        raise ValueError(f"{field} must be a finite number in [{low:g}, {high:g}], got {value!r}")
    return float(value)


def check_random_course(config: RandomCourseConfig) -> None:
    """Raise a ValueError naming the field of ``config`` that is not finite, out of
    :data:`RANDOM_COURSE_RANGES`, or a (low, high) pair with low > high."""
    count = config.num_pallets
    if not (isinstance(count, tuple) and len(count) == 2
            and all(isinstance(n, int) and not isinstance(n, bool) for n in count)
            and 1 <= count[0] <= count[1] <= MAX_PALLETS):
        raise ValueError("RandomCourseConfig.num_pallets must be whole numbers (low, high) with "
                         f"1 <= low <= high <= {MAX_PALLETS}, got {count!r}")
    for name, (low, high) in RANDOM_COURSE_RANGES.items():
        value, field = getattr(config, name), f"RandomCourseConfig.{name}"
        if not isinstance(value, tuple):
            check_number(value, field, low, high)
            continue
        if len(value) != 2:
            raise ValueError(f"{field} must be a (low, high) pair, got {value!r}")
        first, second = (check_number(v, field, low, high) for v in value)
        if first > second:
            raise ValueError(f"{field} must be a (low, high) pair with low <= high, got {value!r}")


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a ``GaitorPallet-v0`` episode besides terrain and command.

    Raises:
        ValueError: naming the field and its accepted range (:data:`ENV_CONFIG_RANGES`,
            :data:`ENV_CONFIG_COUNTS`) when a number is not finite or out of range.
        TypeError: when a flag or a sub-config is of the wrong type.
    """

    physics_dt_s: float = C.PHYSICS_DT_S
    control_dt_s: float = C.CONTROL_DT_S
    kp_nm_per_rad: float = 300.0  # drive PD stiffness
    kd_nms_per_rad: float = 8.0  # drive PD damping
    torque_limit_nm: float | None = None  # None: the URDF's effort limit (80 N·m)
    added_base_mass_kg: float = 0.0  # payload on the base (> 0), or a lighter base (< 0) [kg]
    episode_seconds: float = C.DEFAULT_EPISODE_SECONDS  # the registration's TimeLimit
    min_base_height_m: float = 0.28  # fall: base this close to the terrain below it
    max_tilt_rad: float = 0.8  # fall: |roll| or |pitch| beyond this
    terminate_on_success: bool = True
    joint_noise_rad: float = 0.01  # std of the start pose's joint noise
    yaw_noise_rad: float = 0.02  # half-range of the start yaw noise
    settle_seconds: float = 1.0  # settling of the nominal stance, once per env
    start_settle_seconds: float = 0.2  # settling of each episode's noisy start pose
    start_height_offset_m: float = 0.0  # start this much above the settled stance (drop tests)
    contact_force_threshold_n: float = 1.0  # a foot is in contact above this normal force
    height_map: HeightMapConfig = HeightMapConfig()
    height_map_period_ticks: int = 8  # a new scan every 8 ticks: 50 Hz, like an elevation map
    random_course: RandomCourseConfig = RandomCourseConfig()
    reward_tracking_sigma: float = 0.25  # [m/s] and [rad/s]
    reward_weights: tuple[tuple[str, float], ...] = (
        ("tracking_lin", 1.0), ("tracking_yaw", 0.5), ("alive", 0.5),
        ("effort", 2e-5), ("slip", 0.5))
    render_width: int = 640
    render_height: int = 480

    def __post_init__(self) -> None:
        for name, (low, high) in ENV_CONFIG_RANGES.items():
            check_number(getattr(self, name), f"EnvConfig.{name}", low, high)
        self._check_kinds()
        substeps = self.control_dt_s / self.physics_dt_s
        if abs(substeps - round(substeps)) > 1e-9 or substeps < 1:
            raise ValueError(f"control_dt_s ({self.control_dt_s}) must be a whole multiple of "
                             f"physics_dt_s ({self.physics_dt_s})")

    def _check_kinds(self) -> None:
        """The fields that are not plain numbers: flags, sub-configs, counts, reward weights."""
        kinds = {"terminate_on_success": bool, "height_map": HeightMapConfig,
                 "random_course": RandomCourseConfig}
        for name, kind in kinds.items():
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"EnvConfig.{name} must be a {kind.__name__}, got "
                                f"{getattr(self, name)!r}")
        check_random_course(self.random_course)
        if self.torque_limit_nm is not None:
            check_number(self.torque_limit_nm, "EnvConfig.torque_limit_nm", *TORQUE_LIMIT_RANGE)
        for name, (low, high) in ENV_CONFIG_COUNTS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
                raise ValueError(f"EnvConfig.{name} must be a whole number in [{low}, {high}], "
                                 f"got {value!r}")
        pairs = self.reward_weights
        if not isinstance(pairs, tuple) or not all(
                isinstance(p, tuple) and len(p) == 2 and p[0] in REWARD_TERMS for p in pairs):
            raise ValueError("EnvConfig.reward_weights must be (term, weight) pairs with terms "
                             f"from {REWARD_TERMS}, got {pairs!r}")
        for term, weight in pairs:
            check_number(weight, f"EnvConfig.reward_weights[{term!r}]", -math.inf, math.inf)

    @property
    def substeps(self) -> int:
        return int(round(self.control_dt_s / self.physics_dt_s))



def with_overrides(config: Config, overrides: dict[str, Any], where: str = "config") -> Config:
    """A copy of the dataclass ``config`` with ``overrides`` in place of the fields they name.

    A nested dataclass field takes a dict of its own fields; a (nested) list is taken for a
    (nested) tuple field, and an int for a float field. A field annotated ``X | None`` takes
    None, and, where it holds None, a value of ``X`` (a dict of fields for a dataclass ``X``,
    applied to its defaults). ``where`` names the config in the errors.

    Raises:
        TypeError: if ``overrides`` is not a dict, or a value is not of its field's type.
        ValueError: if a name is not one of the config's fields (or the config's own
            checks refuse the result).
    """
    if not isinstance(overrides, dict):
        raise TypeError(f"{where}: expected a dict of field overrides, "
                        f"got {type(overrides).__name__}")
    fields = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; expected some of "
                         f"{sorted(fields)}")
    hints = _type_hints(type(config))
    changes = {name: _field_value(getattr(config, name), value, f"{where}.{name}",
                                  hints.get(name))
               for name, value in overrides.items()}
    return dataclasses.replace(config, **changes)


def with_finite_overrides(config: Config, overrides: dict[str, Any]) -> Config:
    """:func:`with_overrides` for plain values from outside (parsed JSON, the command line),
    which also refuses nan and inf anywhere in them; errors name the config's class.

    Raises:
        TypeError: if a value is not of its field's type.
        ValueError: if a name is not a field, a number is nan or inf (the field is named),
            or the result fails the config's checks.
    """
    where = type(config).__name__
    check_finite(overrides, where)
    return with_overrides(config, overrides, where)


def check_finite(value: Any, where: str) -> None:
    """Refuse nan and inf anywhere in (nested) override values (dicts, lists, tuples).

    Raises:
        ValueError: naming the field (``where`` and the path into ``value``).
    """
    if isinstance(value, dict):
        for name, item in value.items():
            check_finite(item, f"{where}.{name}")
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            check_finite(item, f"{where}[{i}]")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value}")


def _type_hints(cls: type) -> dict[str, Any]:
    """The resolved annotations of the dataclass ``cls`` ({} where they do not resolve)."""
    try:
        return typing.get_type_hints(cls)
    except (NameError, TypeError):
        return {}


def _optional_kinds(hint: Any) -> tuple[type, ...]:
    """The types besides None of an ``X | None`` annotation; () for any other annotation."""
    args = typing.get_args(hint)
    is_union = typing.get_origin(hint) in (typing.Union, types.UnionType)
    if not is_union or type(None) not in args:
        return ()
    return tuple(typing.get_origin(a) or a for a in args if a is not type(None))


def _field_value(current: Any, value: Any, where: str, hint: Any = None) -> Any:
    """``value`` for a field that now holds ``current``, converted as in :func:`with_overrides`."""
    optional = _optional_kinds(hint)
    if optional and value is None:
        return None
    if current is None and optional:
        kind = next((k for k in optional if dataclasses.is_dataclass(k)), None)
        if kind is not None and isinstance(value, dict):
            return with_overrides(kind(), value, where)
        if float in optional and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if isinstance(value, optional) and (bool in optional or not isinstance(value, bool)):
            return value
        raise TypeError(f"{where}: expected {' or '.join(k.__name__ for k in optional)} or "
                        f"None, got {value!r}")
    if dataclasses.is_dataclass(current):
        value = with_overrides(current, value, where)
    elif isinstance(current, tuple) and isinstance(value, list):
        value = _as_tuple(value)
    elif isinstance(current, float) and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, type(current)):
        raise TypeError(f"{where}: expected {type(current).__name__} like {current!r}, "
                        f"got {value!r}")
    return value


def _as_tuple(value: list) -> tuple:
    """A (nested) list as a (nested) tuple, as JSON cannot write tuples."""
    return tuple(_as_tuple(v) if isinstance(v, list) else v for v in value)


__all__ = ["EnvConfig", "check_finite", "check_number", "with_finite_overrides", "with_overrides"]
