"""A course's JSON text and the errors of reading one name the file."""

import numpy as np
import pytest

from gaitor_env.terrain import Pallet, RandomCourseConfig, TerrainSpec


def test_a_course_is_written_as_indented_json(tmp_path):
    course = TerrainSpec(pallets=(Pallet((2.0, 0.0), (1.0, 1.5), 0.1),), goal_x=3.0)
    text = course.to_json(tmp_path / "course.json")
    assert text.startswith('{\n  "pallets": [\n    {\n      "center": [\n        2.0,')
    assert (tmp_path / "course.json").read_text() == text + "\n"
    assert TerrainSpec.from_json(tmp_path / "course.json") == course


def test_reading_errors_name_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.json"):
        TerrainSpec.from_json(tmp_path / "nowhere.json")
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    with pytest.raises(ValueError, match="broken.json' is not valid JSON"):
        TerrainSpec.from_json(broken)


def test_a_course_dict_with_every_field_reads_back_every_field():
    course = TerrainSpec.from_dict({
        "pallets": [{"center": [2.0, 0.3], "size": [1.0, 1.5], "height": 0.1, "yaw": 0.3}],
        "goal_x": 3.5, "friction": 0.7, "start": [0.2, -0.1, 0.25]})
    assert course.pallets == (Pallet((2.0, 0.3), (1.0, 1.5), 0.1, yaw=0.3),)
    assert (course.goal_x, course.friction, course.start) == (3.5, 0.7, (0.2, -0.1, 0.25))
    assert Pallet.from_dict({"center": [1, 2], "size": [1, 1], "height": 0.05}).yaw == 0.0


PALLET = {"center": [2.0, 0.0], "size": [1.0, 1.0], "height": 0.1}


@pytest.mark.parametrize("data, message", [
    (["pallets"], "terrain must be a JSON object, got list"),
    ({"pallets": []}, r"terrain is missing key\(s\) \['goal_x'\]"),
    ({"pallets": 3, "goal_x": 1.0}, "pallets must be a list, got 3"),
    ({"pallets": ["box"], "goal_x": 1.0}, "pallets\\[0\\] must be a JSON object, got str"),
    ({"pallets": [PALLET, {**PALLET, "center": [5.0]}], "goal_x": 1.0},
     r"pallets\[1\]\.center must be a list of 2 numbers, got \[5\.0\]"),
    ({"pallets": [{**PALLET, "yaw": "north"}], "goal_x": 1.0},
     r"pallets\[0\]\.yaw must be a finite number, got 'north'"),
    ({"pallets": [], "goal_x": None}, "goal_x must be a finite number, got None"),
    ({"pallets": [], "goal_x": 1.0, "friction": "ice"}, "friction must be a finite number"),
    ({"pallets": [], "goal_x": 1.0, "start": [0.0, 0.0]}, "start must be a list of 3 numbers"),
])
def test_course_errors_name_the_field_and_the_value(data, message):
    with pytest.raises(ValueError, match="^" + message):
        TerrainSpec.from_dict(data)


def test_a_pallet_read_alone_is_named_pallet():
    with pytest.raises(ValueError, match=r"^pallet\.height must be a finite number, got nan"):
        Pallet.from_dict({**PALLET, "height": float("nan")})
    with pytest.raises(ValueError, match=r"^pallet is missing key\(s\) \['size'\]"):
        Pallet.from_dict({"center": [0, 0], "height": 0.1})


def test_coerce_names_what_it_got():
    with pytest.raises(TypeError, match="^terrain must be a TerrainSpec, a dict, a JSON path or "
                       "None, got int$"):
        TerrainSpec.coerce(3)


def test_flat_ground_is_infinitely_far_from_any_edge_at_any_batch_shape():
    distance = TerrainSpec.flat().edge_distance(np.zeros((2, 3, 2)))
    assert distance.shape == (2, 3) and (distance == np.inf).all()
    heights = TerrainSpec.flat().height_at(np.ones((2, 3, 2)))
    assert heights.shape == (2, 3) and not heights.any()


def test_random_courses_need_a_generator_and_keep_their_yaw_range():
    config = RandomCourseConfig(max_yaw_rad=0.1)
    with pytest.raises(TypeError, match="^rng must be a numpy Generator, got int$"):
        config.sample(42)
    rng = np.random.default_rng(5)
    yaws = [p.yaw for _ in range(20) for p in config.sample(rng).pallets]
    assert max(np.abs(yaws)) <= 0.1 and min(yaws) < -0.02 and max(yaws) > 0.02


def test_random_courses_place_pallets_one_after_another_along_x():
    """Each pallet starts where the previous one ends (touching) or 0.6-1.2 m further (a gap),
    both happen; none ends past max_course_length_m; centres within +-0.15 m across; the goal
    0.8 m past the last pallet; the config's friction."""
    config = RandomCourseConfig(friction=0.8, max_course_length_m=5.0)
    rng = np.random.default_rng(11)
    gaps, ys = [], []
    for _ in range(40):
        course = config.sample(rng)
        extents = [p.x_extent() for p in course.pallets]
        assert 0.9 <= extents[0][0] <= 1.3 and max(e[1] for e in extents) <= 5.0
        gaps += [b[0] - a[1] for a, b in zip(extents[:-1], extents[1:], strict=True)]
        ys += [p.center[1] for p in course.pallets]
        assert course.goal_x == pytest.approx(max(e[1] for e in extents) + 0.8)
        assert course.friction == 0.8
    touching = [g for g in gaps if abs(g) < 1e-9]
    assert touching and all(0.6 <= g <= 1.2 for g in gaps if abs(g) >= 1e-9)
    assert len(touching) < len(gaps)
    assert max(np.abs(ys)) <= 0.15 and min(ys) < -0.05 and max(ys) > 0.05


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("order", [1, -1])
@pytest.mark.parametrize("overlap, accepted", [(0.0, True), (0.5e-9, True), (1e-3, False)])
def test_pallets_may_touch_within_a_nanometre_but_not_overlap(axis, order, overlap, accepted):
    """2 m squares side by side along x or y, in either order: a shared edge, or an overlap
    below the tolerance (1e-9 m), is touching; 1 mm is an overlap."""
    shift = np.zeros(2)
    shift[axis] = order * (2.0 - overlap)
    a = Pallet((5.0, 0.0), (2.0, 2.0), 0.1)
    b = Pallet(tuple(np.array([5.0, 0.0]) + shift), (2.0, 2.0), 0.05)
    if accepted:
        TerrainSpec(pallets=(a, b), goal_x=10.0)
    else:
        with pytest.raises(ValueError, match="overlap"):
            TerrainSpec(pallets=(a, b), goal_x=10.0)


def test_pallet_checks_and_flat_ground_defaults():
    TerrainSpec(pallets=(Pallet((2.0, 0.0), (1.0, 1.0), 0.125),), goal_x=3.0)  # the highest
    with pytest.raises(ValueError, match=r"^pallets\[0\] must be a Pallet, got dict$"):
        TerrainSpec(pallets=({"center": [2, 0]},), goal_x=3.0)
    with pytest.raises(ValueError,
                       match=r"^pallets\[0\]\.size must be positive, got \[1\.0, 0\.0\]$"):
        TerrainSpec(pallets=(Pallet((2.0, 0.0), (1.0, 0.0), 0.1),), goal_x=3.0)
    assert TerrainSpec.flat() == TerrainSpec(pallets=(), goal_x=100.0, friction=1.0)
    assert TerrainSpec.flat(friction=0.6).friction == 0.6


def test_a_point_on_a_pallets_edge_is_on_the_pallet():
    course = TerrainSpec(pallets=(Pallet((2.0, 0.0), (1.0, 1.0), 0.1),), goal_x=3.0)
    np.testing.assert_array_equal(course.height_at(np.array([[2.5, 0.0], [2.0, -0.5]])),
                                  [0.1, 0.1])
