"""Where the evaluation's episodes and the generator's tasks run: in this process, a local
pool of spawned processes, or a Ray cluster, behind one interface.

An :class:`Executor` runs picklable calls ``fn(*args)``; :meth:`Executor.submit` hands back a
job whose ``get()`` blocks until its result is in. Every worker process runs one BLAS/OpenMP
thread. On Ray each call is a task of one CPU; a task lost with its worker process (killed,
out of memory, its node gone) runs again, up to :data:`RAY_MAX_RETRIES` times, while an
exception raised by the call itself reaches ``get()`` at once. What a call returns does not
depend on where it ran, so the same jobs give the same results on every executor.

    with open_executor(workers=2, ray_address=LOCAL_RAY) as executor:
        results = executor.map(fn, [args_a, args_b])

Ray is optional (``pip install -e ".[cluster]"``); it is imported only by :func:`require_ray`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import socket
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import threadpoolctl

BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
LOCAL_RAY = "local"
"""``ray_address`` of a Ray instance started on this machine for the run (and shut down after)."""
RAY_MAX_RETRIES = 3
"""Reruns of a Ray task whose worker process died under it."""
RAY_INSTALL_HINT = 'pip install -e ".[cluster]"'


class Executor:
    """Runs calls ``fn(*args)`` somewhere; a context manager that closes it on exit.

    Attributes:
        slots: how many calls run at the same time.
    """

    slots: int = 1

    def submit(self, fn: Callable, *args) -> Any:
        """Start ``fn(*args)``; the returned job's ``get()`` gives its result (or raises its
        exception)."""
        raise NotImplementedError

    def map(self, fn: Callable, jobs: list) -> list:
        """``[fn(job) for job in jobs]``, run in parallel, in the order of ``jobs``."""
        running = [self.submit(fn, job) for job in jobs]
        return [job.get() for job in running]

    def split(self, seeds: list) -> list[list]:
        """``seeds`` dealt into the parts that :func:`~gaitor_env.evaluation.map_seeds` runs
        as one call each: one part per slot, round robin (never an empty part but for no
        seeds at all)."""
        parts = max(1, min(self.slots, len(seeds)))
        return [seeds[i::parts] for i in range(parts)]

    def close(self) -> None:
        """Stop the workers (a call still running is abandoned)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Done:
    """A result already computed, in the shape of a job."""

    def __init__(self, value):
        self.value = value

    def get(self):
        return self.value


class InlineExecutor(Executor):
    """Runs each call at once, in this process (one slot), with one BLAS/OpenMP thread as in a
    worker process: a thread count changes the order of BLAS sums, and with it the last bits
    of a closed loop's results (docs/experiments.md#deterministic-qp)."""

    def submit(self, fn: Callable, *args) -> _Done:
        with threadpoolctl.threadpool_limits(limits=1):
            return _Done(fn(*args))


class PoolExecutor(Executor):
    """A pool of ``workers`` spawned processes on this machine, one BLAS thread each."""

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"a pool needs at least one worker process, got {workers}")
        self.slots = workers
        with single_threaded_children():
            self._pool = multiprocessing.get_context("spawn").Pool(workers)

    def submit(self, fn: Callable, *args) -> Any:
        return self._pool.apply_async(fn, args)

    def close(self) -> None:
        self._pool.terminate()


class _RayJob:
    def __init__(self, ray: ModuleType, ref):
        self._ray, self._ref = ray, ref

    def get(self):
        return self._ray.get(self._ref)


class RayExecutor(Executor):
    """Ray tasks of one CPU each, retried when their worker dies.

    ``address`` :data:`LOCAL_RAY` starts a Ray instance of ``workers`` CPUs on this machine;
    any other address (``"10.0.0.1:6379"``, ``"auto"``, ``"ray://head:10001"``) connects to a
    running cluster, whose CPUs are the slots. Where this process is connected to Ray
    already, that connection is used as it is (and left open by :meth:`close`). Workers get
    :func:`worker_env`: one BLAS thread, and this checkout on their ``PYTHONPATH``.

    Raises:
        ImportError: if Ray is not installed (the message names the pip extra).
        ConnectionError: if no cluster answers at ``address``.
    """

    def __init__(self, address: str = LOCAL_RAY, workers: int = 1):
        ray = require_ray()
        self._ray, self._owned, self._remote = ray, not ray.is_initialized(), {}
        if self._owned:
            options = {"log_to_driver": False, "logging_level": "WARNING",
                       "runtime_env": {"env_vars": worker_env()}}
            if address == LOCAL_RAY:
                options.update(num_cpus=workers, include_dashboard=False)
            try:
                _check_reachable(address)
                ray.init(address=address, **options)
            except ConnectionError as err:
                raise ConnectionError(f"no Ray cluster answers at {address!r} ({err}); start "
                                      "one with `ray start --head` and pass the address it "
                                      "prints") from None
        self.slots = max(1, int(ray.cluster_resources().get("CPU", 1)))

    def submit(self, fn: Callable, *args) -> _RayJob:
        if fn not in self._remote:
            self._remote[fn] = self._ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES,
                                                retry_exceptions=False)(fn)
        return _RayJob(self._ray, self._remote[fn].remote(*args))

    def split(self, seeds: list) -> list[list]:
        """One seed a task: a lost worker costs one episode, and idle CPUs take the next."""
        return [[seed] for seed in seeds] or [[]]

    def close(self) -> None:
        if self._owned and self._ray.is_initialized():
            self._ray.shutdown()


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Raise ConnectionError at once where a ``host:port`` address takes no connection (Ray
    itself retries for minutes)."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return  # "auto", "local": Ray resolves them
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise ConnectionError(str(err)) from None


def open_executor(workers: int = 1, ray_address: str | None = None) -> Executor:
    """Ray (at ``ray_address``; :data:`LOCAL_RAY`: a local instance of ``workers`` CPUs) when
    an address is given, else ``workers`` local processes (1: this process)."""
    if ray_address is not None:
        return RayExecutor(ray_address, workers)
    return PoolExecutor(workers) if workers > 1 else InlineExecutor()


def optional_ray(address: str | None,
                 workers: int = 1) -> contextlib.AbstractContextManager[Executor | None]:
    """A context of a :class:`RayExecutor` at ``address`` (``--ray``), or of None (the
    caller's local pool) where ``address`` is None."""
    return RayExecutor(address, workers) if address is not None else contextlib.nullcontext()


def require_ray() -> ModuleType:
    """The ``ray`` module.

    Raises:
        ImportError: if Ray is not installed, with the command that installs it.
    """
    try:
        import ray
    except ImportError as err:
        raise ImportError(f"--ray needs Ray, which is not installed ({err}); install it with "
                          f"{RAY_INSTALL_HINT} (on every node of the cluster)") from None
    return ray


def worker_env() -> dict[str, str]:
    """Environment variables of Ray's worker processes: one BLAS/OpenMP thread each, and the
    folder holding this package first on ``PYTHONPATH`` when it is a source checkout (so a
    checkout that is not pip-installed imports on every worker)."""
    env = dict.fromkeys(BLAS_THREAD_VARS, "1")
    root = Path(__file__).resolve().parents[1]
    if (root / "pyproject.toml").is_file():
        paths = [str(root)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
                               if p and p != str(root)]
        env["PYTHONPATH"] = os.pathsep.join(paths)
    return env


@contextlib.contextmanager
def single_threaded_children() -> Iterator[None]:
    """Worker processes started inside get one BLAS/OpenMP thread each: with as many workers
    as cores, more threads only fight over them."""
    saved = {n: os.environ.get(n) for n in BLAS_THREAD_VARS}
    os.environ.update(dict.fromkeys(BLAS_THREAD_VARS, "1"))
    try:
        yield
    finally:
        for n, v in saved.items():
            if v is None:
                os.environ.pop(n, None)
            else:
                os.environ[n] = v


__all__ = ["LOCAL_RAY", "RAY_INSTALL_HINT", "RAY_MAX_RETRIES", "Executor", "InlineExecutor",
           "PoolExecutor", "RayExecutor", "open_executor", "optional_ray", "require_ray",
           "single_threaded_children", "worker_env"]
