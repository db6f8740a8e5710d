"""Checked command-line values: argparse ``type=`` callables for the scripts' numbers and paths.

Each raises :class:`argparse.ArgumentTypeError` with the accepted range and what came, so
argparse names the option and exits with code 2 before any work starts, e.g.
``argument --minutes: must be a finite number > 0, got 'nan'``.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Callable
from pathlib import Path

from gaitor_env.parallel import LOCAL_RAY, require_ray

_RAY_ADDRESS = re.compile(r"(ray://)?[A-Za-z0-9_.\-]+:[0-9]{1,5}|auto|" + LOCAL_RAY)


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def finite_float(text: str) -> float:
    """Any finite number (no nan, no inf)."""
    return _float(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def float_in(low: float, high: float, unit: str = "") -> Callable[[str], float]:
    """A ``type=`` for a finite number in ``[low, high]`` (``unit`` in the message)."""
    def parse(text: str) -> float:
        value = _float(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(
                f"must be a finite number in [{low:g}, {high:g}]{' ' + unit if unit else ''}, "
                f"got {text!r}")
        return value
    parse.__name__ = "number"
    return parse


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (seeds)."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def max_workers() -> int:
    """The most worker processes a script starts unless told to exceed it: the machine's
    cores (each worker holds its own env and controller, about 450 MB)."""
    return os.cpu_count() or 1


def worker_count(text: str) -> int:
    """An integer in ``[1, max_workers()]``; see :func:`check_workers` for ``--force-workers``."""
    value = positive_int(text)
    return value


def check_workers(parser: argparse.ArgumentParser, workers: int, force: bool) -> None:
    """Refuse (exit 2) more workers than :func:`max_workers` unless ``force``."""
    if workers > max_workers() and not force:
        parser.error(f"argument --workers: must be at most {max_workers()} (this machine's "
                     f"cores; each worker holds about 450 MB), got {workers}; pass "
                     "--force-workers to start more")


def ray_address(text: str) -> str:
    """``--ray ADDRESS``: a running Ray cluster's ``host:port`` (``ray start --head`` prints
    it), ``ray://host:port`` (Ray Client), ``auto`` (the cluster this machine is part of) or
    ``local`` (a Ray instance started for the run)."""
    if not _RAY_ADDRESS.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"must be a Ray cluster address such as 10.0.0.1:6379, ray://head:10001, auto or "
            f"{LOCAL_RAY}, got {text!r}")
    return text


def add_ray_option(parser: argparse.ArgumentParser) -> None:
    """``--ray [ADDRESS]``: run on Ray (``args.ray``: the address, :data:`LOCAL_RAY` without
    one, None without the option: the local pool)."""
    parser.add_argument("--ray", nargs="?", const=LOCAL_RAY, default=None, type=ray_address,
                        metavar="ADDRESS",
                        help="run the episodes as Ray tasks: without ADDRESS on a Ray instance "
                             "started here with --workers CPUs, with ADDRESS (host:port of "
                             "`ray start --head`, or auto) on that cluster; docs/cluster.md")


def check_ray(parser: argparse.ArgumentParser, address: str | None) -> None:
    """Refuse (exit 2) ``--ray`` where Ray is not installed, naming the command that
    installs it."""
    if address is None:
        return
    try:
        require_ray()
    except ImportError as err:
        parser.error(f"argument --ray: {err}")


def add_parallel_options(parser: argparse.ArgumentParser) -> None:
    """``--workers N`` (default: 2, or the cores if fewer), ``--force-workers`` and ``--ray
    [ADDRESS]`` (:func:`add_ray_option`): where a script's episodes run; checked by
    :func:`check_parallel_options` once parsed."""
    parser.add_argument("--workers", type=worker_count, default=min(2, max_workers()),
                        help=f"worker processes, at most {max_workers()} (the cores) unless "
                             "--force-workers")
    parser.add_argument("--force-workers", action="store_true",
                        help="allow more --workers than cores (each holds about 450 MB)")
    add_ray_option(parser)


def check_parallel_options(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse (exit 2) the options of :func:`add_parallel_options` that cannot run here."""
    check_workers(parser, args.workers, args.force_workers)
    check_ray(parser, args.ray)


def output_path(text: str) -> Path:
    """A file to write: not a directory, an existing file writable, and its folder either
    a writable directory or creatable (its nearest existing ancestor a writable directory)."""
    if not text:
        raise argparse.ArgumentTypeError("must be a file path, got ''")
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"must be a file path, got the directory {text!r}")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not writable")
    _check_creatable(path.parent, text)
    return path


def output_dir(text: str) -> Path:
    """A folder to write into: a writable directory, or one that can be created."""
    if not text:
        raise argparse.ArgumentTypeError("must be a folder path, got ''")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"must be a folder, got the file {text!r}")
    _check_creatable(path, text)
    return path


def _check_creatable(folder: Path, text: str) -> None:
    """``folder`` is a writable directory or can be made under one."""
    ancestor = folder.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: {str(ancestor)!r} is a file, "
                                         "not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: the folder {str(ancestor)!r} "
                                         "is not writable")


__all__ = ["add_ray_option", "check_ray", "check_workers", "finite_float", "float_in",
           "max_workers", "non_negative_int", "output_dir", "output_path", "positive_float",
           "positive_int", "ray_address", "worker_count"]
