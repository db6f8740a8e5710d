"""Operator commands: base heading ``(vx, vy, yaw_rate)``, continuous gait label and cadence.

A command is given as a dict ``{"vx", "vy", "yaw_rate", "gait", "cadence"}`` (all optional;
velocities in the base frame [m/s, rad/s], gait label in [-1, 1] with trot 1, crawl 0, pace -1,
cadence in gait cycles per second [Hz], ``None`` for the gait's default), or as a schedule: a
list of such dicts each with a start time ``"t"`` [s], held until the next one. A
:class:`CommandSchedule` built in code may also interpolate linearly between its keyframes,
which is how smooth gait transitions are commanded.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Sequence
from typing import Any, Literal, get_args

import numpy as np

from gaitor_env.gaits import GAIT_TABLE, between_gaits

# Limits of the command entries, also the bounds of the observation's "command" Box.
COMMAND_LOW = np.array([-1.0, -0.5, -1.0, -1.0, 0.2])  # vx, vy, yaw_rate, gait, cadence
COMMAND_HIGH = np.array([1.0, 0.5, 1.0, 1.0, 3.0])
COMMAND_KEYS = ("vx", "vy", "yaw_rate", "gait", "cadence")

Interpolation = Literal["hold", "linear"]
"""How a :class:`CommandSchedule` moves from one keyframe to the next."""


def default_cadence(gait: float) -> float:
    """Cadence [Hz] for a gait label, piecewise-linear between pace (-1), crawl (0), trot (1)."""
    return between_gaits(gait, {name: spec.cadence_hz for name, spec in GAIT_TABLE.items()})


@dataclasses.dataclass(frozen=True)
class Command:
    """One operator command."""

    vx: float = 0.0  # [m/s], base frame, forward
    vy: float = 0.0  # [m/s], base frame, left
    yaw_rate: float = 0.0  # [rad/s]
    gait: float = GAIT_TABLE["trot"].label  # continuous gait label: trot 1, crawl 0, pace -1
    cadence: float | None = None  # [Hz] gait cycles per second; None: default for the gait

    def __post_init__(self) -> None:
        if self.cadence is None:
            object.__setattr__(self, "cadence", default_cadence(self.gait))
        for key, low, high in zip(COMMAND_KEYS, COMMAND_LOW, COMMAND_HIGH, strict=True):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                    or not math.isfinite(value):
                raise ValueError(f"command {key!r} must be a finite number, got {value!r}")
            if not low <= value <= high:
                raise ValueError(f"command {key!r} must be in [{low}, {high}], got {value}")
            object.__setattr__(self, key, float(value))

    @classmethod
    def from_dict(cls, data: Any) -> Command:
        if not isinstance(data, dict):
            raise ValueError(f"a command must be a dict with keys {list(COMMAND_KEYS)}, "
                             f"got {type(data).__name__}")
        unknown = set(data) - set(COMMAND_KEYS)
        if unknown:
            raise ValueError(f"unknown command key(s) {sorted(unknown)}; allowed: "
                             f"{list(COMMAND_KEYS)} (and 't' in a schedule)")
        return cls(**data)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def as_array(self) -> np.ndarray:
        """(5,) [vx, vy, yaw_rate, gait, cadence], the observation's "command" entry."""
        return np.array([self.vx, self.vy, self.yaw_rate, self.gait, self.cadence])


@dataclasses.dataclass(frozen=True)
class CommandSchedule:
    """Commands over time: keyframe ``i`` starts at ``times[i]`` [s]; ``times[0] == 0``.

    With ``interpolation="hold"`` a keyframe is held until the next one; with ``"linear"`` every
    entry ramps linearly from one keyframe to the next (after the last one it is held).
    """

    times: tuple[float, ...]
    commands: tuple[Command, ...]
    interpolation: Interpolation = "hold"

    def __post_init__(self) -> None:
        times = tuple(_start_time(t, i) for i, t in enumerate(self.times))
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "commands", tuple(self.commands))
        if len(self.times) != len(self.commands) or not self.times:
            raise ValueError("a command schedule needs one start time per command, at least one")
        for i, command in enumerate(self.commands):
            if not isinstance(command, Command):
                raise TypeError(f"command schedule entry {i} must be a Command, got "
                                f"{type(command).__name__}")
        if self.times[0] != 0.0:
            raise ValueError(f"the first command must start at t=0, got t={self.times[0]}")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError(f"command start times must increase, got {list(self.times)}")
        if self.interpolation not in get_args(Interpolation):
            raise ValueError(f"interpolation must be one of {get_args(Interpolation)}, got "
                             f"{self.interpolation!r}")
        table = np.stack([c.as_array() for c in self.commands])  # (K, 5)
        object.__setattr__(self, "_table", table)
        object.__setattr__(self, "_first", table[0])

    @classmethod
    def constant(cls, command: Command) -> CommandSchedule:
        return cls(times=(0.0,), commands=(command,))

    @classmethod
    def coerce(cls, command: CommandSchedule | Command | dict | Sequence[dict]) -> \
            CommandSchedule:
        """Accept a schedule, a command, a command dict or a list of dicts with ``"t"``."""
        if isinstance(command, CommandSchedule):
            return command
        if isinstance(command, Command):
            return cls.constant(command)
        if isinstance(command, dict):
            return cls.constant(Command.from_dict(command))
        if isinstance(command, (list, tuple)):
            times, commands = [], []
            for i, entry in enumerate(command):
                if not isinstance(entry, dict) or "t" not in entry:
                    raise ValueError(f"command schedule entry {i} must be a dict with a start "
                                     f"time 't', got {entry!r}")
                entry = dict(entry)
                times.append(entry.pop("t"))
                commands.append(Command.from_dict(entry))
            return cls(times=tuple(times), commands=tuple(commands))
        raise TypeError("command must be a dict, a list of dicts with 't', a Command or a "
                        f"CommandSchedule, got {type(command).__name__}")

    def at(self, t: float) -> np.ndarray:
        """(5,) command entries [vx, vy, yaw_rate, gait, cadence] in force at time ``t`` [s]."""
        if len(self.times) == 1:
            return self._first.copy()
        k = max(int(np.searchsorted(self.times, t, side="right")) - 1, 0)
        before_first = t < self.times[0]  # held, not extrapolated backwards
        if self.interpolation == "hold" or k == len(self.times) - 1 or before_first:
            return self._table[k].copy()
        w = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        return (1 - w) * self._table[k] + w * self._table[k + 1]

    def to_list(self) -> list[dict]:
        return [{"t": t, **c.to_dict()} for t, c in zip(self.times, self.commands, strict=True)]


def _start_time(t: Any, i: int) -> float:
    """Keyframe ``i``'s start time ``t`` [s] as a float, refused unless a finite number."""
    if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t):
        raise ValueError(f"command schedule entry {i}: 't' must be a finite number of seconds "
                         f">= 0, got {t!r}")
    return float(t)


def random_command(rng: np.random.Generator) -> Command:
    """Trot or crawl (equally likely) straight ahead, at a speed drawn uniformly from the gait's
    range in :data:`~gaitor_env.gaits.GAIT_TABLE`, as the pallet courses need."""
    spec = GAIT_TABLE["trot"] if rng.random() < 0.5 else GAIT_TABLE["crawl"]
    return Command(vx=float(rng.uniform(*spec.speed_range_mps)), gait=spec.label)
