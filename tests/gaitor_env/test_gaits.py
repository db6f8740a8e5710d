"""gaitor_env.gaits: the one table of per-gait numbers, and what reads it."""

import dataclasses

import pytest

from gaitor_env.gaits import (
    GAIT_LABELS,
    GAIT_NAMES,
    GAIT_TABLE,
    PALLET_GAITS,
    GaitSpec,
    between_gaits,
    gait_spec,
    speed_ranges,
)


def test_labels_are_the_papers():
    assert GAIT_NAMES == ("trot", "crawl", "pace") and tuple(GAIT_TABLE) == GAIT_NAMES
    assert GAIT_LABELS == {"trot": 1.0, "crawl": 0.0, "pace": -1.0}
    assert all(spec.name == name for name, spec in GAIT_TABLE.items())


def test_evaluation_and_analysis_speeds_lie_in_each_gaits_range():
    assert {n: s.evaluation_speed_mps for n, s in GAIT_TABLE.items()} == \
        {"trot": 0.5, "crawl": 0.15, "pace": 0.3}
    for spec in GAIT_TABLE.values():
        low, high = spec.speed_range_mps
        assert low <= spec.evaluation_speed_mps <= high, spec.name
        assert low <= spec.analysis_speed_mps <= high, spec.name
    assert GAIT_TABLE["trot"].evaluation_command == {"vx": 0.5, "gait": 1.0}


def test_cadences_give_the_swing_durations():
    # Swing time = (1 - duty factor) / cadence: trot 0.36 s at duty 0.5 (the paper's swing).
    assert 0.5 / GAIT_TABLE["trot"].cadence_hz == pytest.approx(0.36)
    assert 0.2 / GAIT_TABLE["crawl"].cadence_hz == pytest.approx(0.4)
    assert 0.5 / GAIT_TABLE["pace"].cadence_hz == pytest.approx(0.2)


def test_speed_ranges_of_the_dataset_and_of_the_pallet_gaits():
    assert PALLET_GAITS == ("trot", "crawl")
    assert speed_ranges() == (("trot", 0.3, 0.6), ("crawl", 0.1, 0.2), ("pace", 0.1, 0.3))
    assert speed_ranges(PALLET_GAITS) == (("trot", 0.3, 0.6), ("crawl", 0.1, 0.2))


def test_between_gaits_is_piecewise_linear_in_the_label():
    values = {"trot": 10.0, "crawl": 2.0, "pace": -4.0}
    assert [between_gaits(g, values) for g in (1.0, 0.5, 0.0, -0.5, -1.0, 2.0)] == \
        [10.0, 6.0, 2.0, -1.0, -4.0, 10.0]


def test_lookup_and_validation():
    assert gait_spec("crawl") is GAIT_TABLE["crawl"]
    with pytest.raises(ValueError, match="unknown gait 'gallop'"):
        gait_spec("gallop")
    with pytest.raises(ValueError, match="speed range"):
        dataclasses.replace(GAIT_TABLE["trot"], speed_range_mps=(0.6, 0.3))
    with pytest.raises(ValueError, match="cadence"):
        dataclasses.replace(GAIT_TABLE["trot"], cadence_hz=0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        GAIT_TABLE["trot"].label = 0.5  # type: ignore[misc]
    assert isinstance(GAIT_TABLE["pace"], GaitSpec)


def test_dataset_gait_names_follow_the_table_labels():
    from gaitor_env.dataset.schema import gait_name

    assert [gait_name(g) for g in (1.0, 0.0, -1.0, 0.4, 0.6, -0.7)] == \
        ["trot", "crawl", "pace", "crawl", "trot", "pace"]
