"""A course's JSON text and the errors of reading one name the file."""

import pytest

from gaitor_env.terrain import Pallet, TerrainSpec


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
