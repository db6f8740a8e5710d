"""Atomic file writes: a file appears under its final name complete, or not at all.

The content is written to a temporary file in the same folder (so the rename stays on one file
system), optionally flushed to disk with ``fsync``, and then renamed over the final name with
``os.replace``. A write that fails, or a process killed mid-write, leaves the final name as it
was; a failure also removes the temporary file. Temporary names end in ``.tmp``.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

TMP_SUFFIX = ".tmp"


@contextlib.contextmanager
def atomic_path(path: str | Path, *, fsync: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write to; on a clean exit it becomes ``path``.

    Args:
        path: the final name; its folder is created if missing.
        fsync: flush the written file to disk before the rename (survives a power loss).

    Yields:
        A path in ``path``'s folder, named ``.<name>.<random>.tmp``, where nothing is yet: the
        caller creates the file there (with the permissions a plain write would give it).

    Example::

        with atomic_path("out/report.json") as tmp:
            tmp.write_text(text)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:12]}{TMP_SUFFIX}")
    try:
        yield tmp
        if fsync:
            with open(tmp, "rb") as written:
                os.fsync(written.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str, *, fsync: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`); returns ``path``."""
    path = Path(path)
    with atomic_path(path, fsync=fsync) as tmp:
        tmp.write_text(text)
    return path


__all__ = ["TMP_SUFFIX", "atomic_path", "atomic_write_text"]
