"""The timing rule every benchmark script shares: the fastest of a few calls, on a machine other jobs share."""

from __future__ import annotations

import time

__all__ = ["best_of"]


def best_of(fn, repeat=3, limit=2.0):
    """``(seconds, result)``: the fastest of `repeat` calls of `fn` (one call if it takes more than `limit` s).

    The same rule for every solver: a single short timing on this shared machine varies by up to 2x (first-call
    effects, other jobs), the minimum much less.
    """
    best, out = None, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t0
        best = dt if best is None else min(best, dt)
        if dt > limit:
            break
    return best, out
