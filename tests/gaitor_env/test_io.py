"""gaitor_env.io: a file appears complete under its final name, or not at all."""

import os

import pytest

from gaitor_env.io import TMP_SUFFIX, atomic_path, atomic_write_text


def test_write_creates_the_folder_and_leaves_no_temporary(tmp_path):
    path = atomic_write_text(tmp_path / "sub" / "report.json", '{"a": 1}', fsync=True)
    assert path.read_text() == '{"a": 1}'
    assert sorted(p.name for p in path.parent.iterdir()) == ["report.json"]


def test_the_temporary_sits_beside_the_target_until_the_rename(tmp_path):
    target = tmp_path / "fig.png"
    target.write_text("old")
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path and tmp.name.endswith(TMP_SUFFIX) and not tmp.exists()
        tmp.write_bytes(b"new")
        assert target.read_text() == "old"  # not replaced before the block ends
    assert target.read_bytes() == b"new" and not tmp.exists()


def test_a_failed_write_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "data.h5"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="disk full"):
        with atomic_path(target, fsync=True) as tmp:
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["data.h5"]


def test_a_failed_first_write_leaves_nothing_under_the_final_name(tmp_path):
    target = tmp_path / "metadata.json"
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(target) as tmp:
            tmp.write_text("{")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_two_writes_use_different_temporaries(tmp_path):
    with atomic_path(tmp_path / "x") as a, atomic_path(tmp_path / "x") as b:
        assert a != b
        a.write_text("a")
        b.write_text("b")
    assert (tmp_path / "x").read_text() == "a"  # the outer block renames last
    assert os.listdir(tmp_path) == ["x"]
