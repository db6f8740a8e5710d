"""Assembling and reading a dataset directory (layout:
:mod:`gaitor_env.dataset.schema`).

Generation writes each finished episode to ``<dir>/episodes/`` as its own file, atomically;
:func:`assemble` then builds ``<dir>/data/main_data.hdf5`` and ``metadata.json`` from them (and
from the episodes already assembled), again through temporary files and renames, and removes the
episode files once the main file holds them. A run killed at any moment therefore never leaves
a half-written file under a final name, and the main file and the episode files together are
the source of truth for ``--resume`` (:func:`kept_episodes`).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from gaitor_env.dataset.schema import FORMAT, STEP_KEYS, dataset_format, minari_metadata
from gaitor_env.errors import DatasetError
from gaitor_env.io import atomic_path, atomic_write_text

EPISODES_DIR = "episodes"
DATA_DIR = "data"
MAIN_FILE = "main_data.hdf5"
METADATA_FILE = "metadata.json"
FORMATS_BEFORE_STAMP = "gaitor.dataset/1"  # episodes without a "format" attribute


def episode_file_name(index: int, seed: int) -> str:
    return f"task-{index:06d}-seed-{seed}.h5"


def parse_episode_file_name(name: str) -> tuple[int, int]:
    stem = name[: -len(".h5")]
    _, index, _, seed = stem.split("-")
    return int(index), int(seed)


def finished_episode_files(root: str | Path) -> list[Path]:
    """Complete episode files (no temporaries), in task order."""
    folder = Path(root) / EPISODES_DIR
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.glob("task-*.h5"))


def assemble(root: str | Path, *, observation_space, action_space, env_spec_json: str,
             extra: dict) -> Path:
    """Build ``data/main_data.hdf5`` and ``data/metadata.json`` from the episodes already
    assembled there and the episode files, then delete the episode files: one copy remains.

    Episodes are ordered by task index (a task in both keeps one copy). The main file is
    written to a temporary file, flushed and renamed, then the metadata; only then are the
    episode files removed, so a run killed at any point holds every kept episode in the main
    file, in its own file, or in both. A folder assembled already, with no new episode file,
    is left as it is.

    Raises:
        DatasetError: if an episode (file or assembled) is of another format than
            :data:`~gaitor_env.dataset.schema.FORMAT`, or the main file cannot be read.
    """
    root = Path(root)
    data = root / DATA_DIR
    data.mkdir(parents=True, exist_ok=True)
    shards, main = finished_episode_files(root), data / MAIN_FILE
    if not shards and main.is_file() and (data / METADATA_FILE).is_file():
        return data
    sources = {index: (main, name) for index, name in _assembled_tasks(main).items()}
    for path in shards:
        sources.setdefault(parse_episode_file_name(path.name)[0], (path, "episode"))
    total_steps, seeds = 0, []
    with atomic_path(main, fsync=True) as tmp, \
            h5py.File(tmp, "w", track_order=True) as dst:
        for i, index in enumerate(sorted(sources)):
            path, name = sources[index]
            with h5py.File(path, "r") as src:
                _check_episode_format(src[name], f"{path}:{name}")
                src.copy(src[name], dst, name=f"episode_{i}")
            group = dst[f"episode_{i}"]
            group.attrs["id"], group.attrs["task"] = i, index
            total_steps += int(group.attrs["total_steps"])
            seeds.append(int(group.attrs["seed"]))
    _fsync_dir(data)
    meta = minari_metadata(observation_space=observation_space, action_space=action_space,
                           env_spec_json=env_spec_json, total_episodes=len(sources),
                           total_steps=total_steps,
                           extra={**extra, "format": FORMAT, "episode_seeds": seeds})
    atomic_write_text(data / METADATA_FILE, json.dumps(meta), fsync=True)
    _fsync_dir(data)
    for path in shards:  # every one is in the main file, on disk
        path.unlink()
    if shards:
        _fsync_dir(root / EPISODES_DIR)
    return data


def _fsync_dir(folder: Path) -> None:
    """Make the renames and removals in ``folder`` durable (POSIX; a no-op where folders
    cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _check_episode_format(group: h5py.Group, where: str) -> None:
    found = _decode_attr(group.attrs.get("format", FORMATS_BEFORE_STAMP))
    if found != FORMAT:
        raise DatasetError(f"{where} is an episode of format {found!r}; this version writes "
                           f"{FORMAT!r} and does not mix the two in one dataset: finish that run "
                           "with the version that started it, or start a new --out")


def _assembled_tasks(main: Path) -> dict[int, str]:
    """Task index -> episode group of an assembled main file ({} where there is none)."""
    if not main.is_file():
        return {}
    try:
        with h5py.File(main, "r") as f:
            return {int(f[name].attrs["task"]): name for name in f}
    except (OSError, KeyError, ValueError) as err:
        raise DatasetError(f"{main} cannot be read to add episodes to it (truncated or "
                           f"corrupt?): {err}") from err


def kept_episodes(root: str | Path) -> dict[int, dict]:
    """Task index -> ``{"seed", "gait", "seconds"}`` of every kept episode of a run: those
    assembled in the main file and those in their own files.

    Raises:
        DatasetError: if one is of another format than the one this version writes (a run of
            another version, which this one must not continue), or cannot be read.
    """
    root = Path(root)
    out = {}
    main = root / DATA_DIR / MAIN_FILE
    for path, names in [(main, _assembled_tasks(main))] + [
            (p, {parse_episode_file_name(p.name)[0]: "episode"})
            for p in finished_episode_files(root)]:
        if not names:
            continue
        with h5py.File(path, "r") as f:
            for index, name in names.items():
                _check_episode_format(f[name], f"{path}:{name}")
                attrs = f[name].attrs
                out.setdefault(index, {"seed": int(attrs["seed"]), "gait": _decode_attr(
                    attrs["gait"]), "seconds": float(attrs["seconds"])})
    return out


def size_on_disk(root: str | Path) -> int:
    """[bytes] the files under ``root``, together."""
    return sum(p.stat().st_size for p in Path(root).rglob("*") if p.is_file())


def _data_dir(path: str | Path) -> Path:
    """Accept the dataset directory, its data/ folder or the main file."""
    path = Path(path)
    if path.is_file():
        path = path.parent
    if (path / DATA_DIR / MAIN_FILE).exists() or (path / DATA_DIR / METADATA_FILE).exists():
        path = path / DATA_DIR
    if not (path / METADATA_FILE).is_file():
        raise FileNotFoundError(f"no dataset at {path}: expected {DATA_DIR}/{METADATA_FILE} and "
                                f"{DATA_DIR}/{MAIN_FILE} (run scripts/generate_dataset.py)")
    return path


_EPISODE_NAME = re.compile(r"episode_\d+")


def _read_metadata(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DatasetError(f"{path} is not valid JSON: {err}") from err
    if not isinstance(meta, dict):
        raise DatasetError(f"{path} must hold a JSON object (Minari's metadata), got "
                           f"{type(meta).__name__}")
    return meta


def _read_keys(group: h5py.Group, keys) -> dict:
    keys = list(group.keys() if keys is None else keys)
    missing = [k for k in keys if k not in group]
    if missing:
        raise DatasetError(f"{group.file.filename}: {group.name} lacks {missing}")
    return {k: group[k][()] for k in keys}


class DatasetReader:
    """The project's reader: each episode as a dict of numpy arrays.

    ``episode(i)`` returns ``{"observations": {key: (T+1, ...)}, "actions": (T, 36),
    "rewards"/"terminations"/"truncations": (T,), "infos": {field: (T+1, ...)},
    "attrs": {...}}``.
    """

    def __init__(self, path: str | Path):
        self.data_dir = _data_dir(path)
        self.metadata = _read_metadata(self.data_dir / METADATA_FILE)
        self.format = dataset_format(self.metadata, self.data_dir / METADATA_FILE)
        self.main_file = self.data_dir / MAIN_FILE
        try:
            with h5py.File(self.main_file, "r") as f:
                names = list(f.keys())
        except (OSError, ValueError) as err:
            raise DatasetError(f"{self.main_file} is not a readable HDF5 file (truncated or "
                               f"corrupt?): {err}") from err
        odd = [n for n in names if not _EPISODE_NAME.fullmatch(n)]
        if odd:
            raise DatasetError(f"{self.main_file} holds {odd[:3]}: expected only groups "
                               f"'episode_<i>' (a dataset of scripts/generate_dataset.py)")
        self._names = sorted(names, key=lambda n: int(n.split("_")[1]))

    def __len__(self) -> int:
        return len(self._names)

    def episode(self, index: int, observations=None, infos=None) -> dict:
        """Episode ``index``; ``observations``/``infos``: the keys to read (default all)."""
        try:
            with h5py.File(self.main_file, "r") as f:
                group = f[self._names[index]]
                missing = [k for k in (*STEP_KEYS, "observations", "infos") if k not in group]
                if missing:
                    raise DatasetError(f"episode {index} of {self.main_file} lacks {missing}")
                out = {k: group[k][()] for k in STEP_KEYS}
                out["observations"] = _read_keys(group["observations"], observations)
                out["infos"] = _read_keys(group["infos"], infos)
                out["attrs"] = {k: _decode_attr(v) for k, v in group.attrs.items()}
        except (OSError, KeyError) as err:
            raise DatasetError(f"episode {index} of {self.main_file} cannot be read (corrupt "
                               f"data or failed checksum?): {err}") from err
        return out

    def __iter__(self) -> Iterator[dict]:
        for i in range(len(self)):
            yield self.episode(i)

    def iter_episodes(self, observations=None, infos=None) -> Iterator[dict]:
        """Episodes with only the given observation and info keys read."""
        for i in range(len(self)):
            yield self.episode(i, observations, infos)


def _decode_attr(value):
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "[{":
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    return value.item() if isinstance(value, np.generic) else value


__all__ = ["DatasetReader", "assemble", "episode_file_name", "finished_episode_files",
           "kept_episodes", "parse_episode_file_name", "size_on_disk"]
