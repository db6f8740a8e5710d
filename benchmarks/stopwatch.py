"""A callable wrapper that accumulates the time spent in the callable (the benchmarks' timer)."""

import time


class Stopwatch:
    """Wraps ``fn``; ``per_call_us()`` is the mean time per call in microseconds."""

    def __init__(self, fn):
        self.fn, self.seconds, self.calls = fn, 0.0, 0

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return self.fn(*args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - start
            self.calls += 1

    def per_call_us(self) -> float:
        return 1e6 * self.seconds / max(self.calls, 1)
