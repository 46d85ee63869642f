"""Small timing helpers shared by the benchmark scripts."""

import os
import statistics
import sys
import tempfile
import time


def cold_cache_if_requested() -> bool:
    """With ``--cold`` on the command line, use an empty numba/zdcontrol cache."""
    if "--cold" not in sys.argv:
        return False
    os.environ["ZDCONTROL_CACHE_DIR"] = tempfile.mkdtemp(prefix="zdc-bench-")
    return True


def best_of(fn, repeats: int):
    """Run ``fn`` ``repeats`` times; return (last result, min s, median s)."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return result, min(times), statistics.median(times)


def row(label: str, best: float, median: float) -> str:
    return f"{label:<52s} {best * 1e3:10.2f} ms  (median {median * 1e3:.2f} ms)"
