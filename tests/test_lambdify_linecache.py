"""Generated functions and linecache: collecting one never breaks a debugger.

pdb (and so doctest, which resets a pdb before every docstring) calls
``linecache.checkcache()``, which lists the cache's keys and then reads each
entry. sympy's lambdify files its generated source there and deletes the
entry when the function is garbage-collected: a collection during that loop
made it raise ``KeyError('<lambdifygenerated-N>')`` in a late doctest of a
long test run. The collection is forced here, inside the loop, at the
``os.stat`` of a real file listed before the generated function.
"""

import gc
import linecache

import sympy as sp

from zdcontrol.symbolic.names import lambdify


def test_a_collection_inside_checkcache_finds_no_entry_to_lose(monkeypatch):
    linecache.getlines(__file__)  # a real file's entry, checked with os.stat
    linecache.cache[__file__] = linecache.cache.pop(__file__)  # listed first
    real_stat = linecache.os.stat
    collected = []

    def stat_and_collect(path, *args, **kwargs):
        if not collected:
            collected.append(gc.collect())
        return real_stat(path, *args, **kwargs)

    x = sp.Symbol("x", real=True)
    gc.disable()  # the one collection is the one inside the loop
    try:
        holder = {"f": lambdify([x], x**2 + 1, "math")}
        holder["self"] = holder  # a cycle: only the collector frees it
        assert holder["f"](2.0) == 5.0
        del holder
        monkeypatch.setattr(linecache.os, "stat", stat_and_collect)
        linecache.checkcache()
    finally:
        gc.enable()
    assert collected and collected[0] > 0
