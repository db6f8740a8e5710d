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
