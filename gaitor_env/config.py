"""Frozen dataclass configs overridden from plain data (parsed JSON, command-line options)."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

Config = TypeVar("Config")


def with_overrides(config: Config, overrides: dict[str, Any], where: str = "config") -> Config:
    """A copy of the dataclass ``config`` with ``overrides`` in place of the fields they name.

    A nested dataclass field takes a dict of its own fields; a (nested) list is taken for a
    (nested) tuple field, and an int for a float field. ``where`` names the config in the errors.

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
    changes = {name: _field_value(getattr(config, name), value, f"{where}.{name}")
               for name, value in overrides.items()}
    return dataclasses.replace(config, **changes)


def _field_value(current: Any, value: Any, where: str) -> Any:
    """``value`` for a field that now holds ``current``, converted as in :func:`with_overrides`."""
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


__all__ = ["with_overrides"]
