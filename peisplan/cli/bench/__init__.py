"""Benchmarks behind ``peisplan bench``: each prints JSON (timings are medians of repeated runs)."""

import os
import statistics
import time

#: The repository's root, where ``scenarios/`` and ``domains/`` are (benchmarks use the bundled files).
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

#: A case whose first run takes longer than this (seconds) runs once.
REPEAT_BELOW = 1.0


def timed(fn, repeat: int, once_above: float = REPEAT_BELOW):
    """``(median seconds, min seconds, runs, last result)`` of ``fn()``: ``repeat`` runs, one when
    the first takes longer than ``once_above`` seconds."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
        if times[0] > once_above:
            break
    return statistics.median(times), min(times), len(times), result
