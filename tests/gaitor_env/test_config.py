"""Overriding frozen dataclass configs from plain data (gaitor_env.config)."""

import dataclasses

import pytest

from gaitor_env.config import with_overrides


@dataclasses.dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    axes: tuple = (1, 2)


@dataclasses.dataclass(frozen=True)
class Outer:
    steps: int = 3
    name: str = "a"
    inner: Inner = Inner()

    def __post_init__(self) -> None:
        if self.steps < 0:
            raise ValueError("steps must be >= 0")


def test_fields_nested_configs_lists_and_ints_for_floats():
    base = Outer()
    changed = with_overrides(base, {"steps": 5, "inner": {"gain": 2, "axes": [3]}})
    assert changed == Outer(steps=5, inner=Inner(gain=2.0, axes=(3,)))
    assert isinstance(changed.inner.gain, float) and base.inner.gain == 1.0
    assert with_overrides(base, {}) == base


def test_bad_overrides_name_where_they_are():
    with pytest.raises(ValueError, match=r"Outer: unknown field\(s\) \['stps'\]"):
        with_overrides(Outer(), {"stps": 1}, "Outer")
    with pytest.raises(ValueError, match=r"config\.inner: unknown field"):
        with_overrides(Outer(), {"inner": {"gian": 1.0}})
    with pytest.raises(TypeError, match=r"config\.steps: expected int like 3, got 2\.5"):
        with_overrides(Outer(), {"steps": 2.5})
    with pytest.raises(TypeError, match=r"config\.inner\.gain: expected float"):
        with_overrides(Outer(), {"inner": {"gain": True}})
    with pytest.raises(TypeError, match="expected a dict of field overrides, got list"):
        with_overrides(Outer(), [("steps", 1)])
    with pytest.raises(ValueError, match="steps must be >= 0"):  # the config's own check
        with_overrides(Outer(), {"steps": -1})


def test_nested_lists_become_nested_tuples():
    from expert.dataset import GenerationConfig

    config = with_overrides(GenerationConfig(), {"speeds": [["trot", 0.3, 0.5]],
                                                 "segment_s": [1, 2]})
    assert config.speeds == (("trot", 0.3, 0.5),) and config.segment_s == (1, 2)
    assert config.to_dict()["speeds"] == [["trot", 0.3, 0.5]]


@dataclasses.dataclass(frozen=True)
class WithOptionals:
    limit: float | None = 0.7
    schedule: Inner | None = None
    count: int | None = None


def test_optional_fields_take_none_and_a_value_of_their_type_where_they_hold_none():
    base = WithOptionals()
    assert with_overrides(base, {"limit": None}).limit is None
    assert with_overrides(base, {"limit": 1}).limit == 1.0
    # a dataclass that is None now is built from its defaults and the dict's fields
    assert with_overrides(base, {"schedule": {}}).schedule == Inner()
    assert with_overrides(base, {"schedule": {"gain": 3}}).schedule == Inner(gain=3.0)
    assert with_overrides(base, {"count": 4}).count == 4
    with pytest.raises(TypeError, match=r"config\.count: expected int or None, got True"):
        with_overrides(base, {"count": True})
    with pytest.raises(TypeError, match=r"config\.schedule: expected Inner or None, got 2"):
        with_overrides(base, {"schedule": 2})
    with pytest.raises(TypeError, match=r"config\.steps: expected int like 3, got None"):
        with_overrides(Outer(), {"steps": None})  # not Optional: None is refused
