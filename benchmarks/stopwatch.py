"""A callable wrapper that accumulates the time spent in the callable (the benchmarks' timer)."""

import time

import numpy as np


class Stopwatch:
    """Wraps ``fn``; ``per_call_us()`` is the mean time per call in microseconds, ``each`` the
    time [s] of each call and ``calls_us()`` the same in microseconds."""

    def __init__(self, fn):
        self.fn, self.seconds, self.calls, self.each = fn, 0.0, 0, []

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            elapsed = time.perf_counter() - start
            self.seconds += elapsed
            self.calls += 1
            self.each.append(elapsed)

    def per_call_us(self) -> float:
        return 1e6 * self.seconds / max(self.calls, 1)

    def calls_us(self) -> np.ndarray:
        return 1e6 * np.asarray(self.each)
