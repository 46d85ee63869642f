"""The compiled loops of this process, keyed by the loops' content.

:func:`compiled_for` is the one cache of :class:`~zdcontrol.CompiledLoop`
objects that every entry point uses (simulate, simulate_many, monte_carlo,
the engine, the sampled-data loop). It is keyed by a loop's content
(:func:`zdcontrol.sim.fusion.fingerprint`), not by the loop object: a loop
whose parameters, matrices, expressions or blocks change is compiled again,
and two loops with the same content share one compiled loop. It keeps the
:data:`CACHE_SIZE` most recently used loops, and applies the
``backend="auto"`` rule.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from typing import Literal

import control as ct

from ..exceptions import ModelError
from .compiled import CompiledLoop
from .fusion import Unfusable, fingerprint
from .jit import CompiledBackend, jit_for, numba_available
from .loader import numba_cached
from .signature import signature_of

__all__ = ["AUTO_NUMBA_RUNS", "CACHE_SIZE", "compile_loop", "compiled_for"]

#: With ``backend="auto"``, the number of runs of one loop (this call's and
#: the earlier ones in this process) from which numba pays for its
#: compilation.
AUTO_NUMBA_RUNS = 10


class _Entry:
    """What is cached for one loop object: for its current content only."""

    __slots__ = ("builds", "key", "reason", "runs")

    def __init__(self, key):
        self.key = key
        self.builds: dict[bool, CompiledLoop] = {}
        self.reason: str | None = None
        self.runs = 0


#: How many loops the cache keeps (the least recently used go first).
CACHE_SIZE = 64


_CACHE: OrderedDict = OrderedDict()


_LOCK = threading.RLock()


def _entry(loop) -> _Entry:
    key = fingerprint(loop)
    entry = _CACHE.get(key)
    if entry is None:
        entry = _CACHE[key] = _Entry(key)
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    _CACHE.move_to_end(key)
    return entry


def compiled_for(
    loop: ct.InputOutputSystem, backend: str, runs: int = 1
) -> tuple[CompiledLoop | None, str | None, float]:
    """The cached compiled loop for a backend, or why it cannot be fused.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop.
    backend : {"auto", "python", "numba", "compiled"}
        The requested backend; ``"auto"``: ``"numba"`` when numba is
        installed and either its machine code for this loop is already
        compiled (this process or the disk cache) or this loop has been run
        :data:`AUTO_NUMBA_RUNS` times in this process (this call's runs
        included); otherwise ``"python"``. Both give the same numbers (to the
        last bit: the generated arithmetic is the same, see
        :mod:`zdcontrol.sim.codegen`).
    runs : int, default 1
        How many runs the caller is about to make (for ``"auto"``).

    Returns
    -------
    compiled, reason, spent
        Exactly one of ``compiled`` and ``reason`` is None; ``spent`` is the
        compilation time spent by this call.
    """
    with _LOCK:
        entry = _entry(loop)
        entry.runs += runs
        if entry.reason is not None:
            return None, entry.reason, 0.0
        if backend == "auto":
            jit = numba_available() and (
                True in entry.builds
                or entry.runs >= AUTO_NUMBA_RUNS
                or (False in entry.builds and numba_cached(entry.builds[False].source))
            )
        else:
            jit = jit_for(backend)
        if jit in entry.builds:
            return entry.builds[jit], None, 0.0
        start = time.perf_counter()
        name: Literal["python", "numba"] = "numba" if jit else "python"
        try:
            if entry.builds:
                result = next(iter(entry.builds.values())).as_backend(name)
            else:
                result = CompiledLoop(loop, backend=name)
        except Unfusable as exc:
            entry.reason = str(exc)
            return None, entry.reason, time.perf_counter() - start
        if backend == "auto" and not jit and numba_available():
            if numba_cached(result.source):  # known to numba's disk cache: cheap
                jit, result = True, result.as_backend("numba")
        entry.builds[jit] = result
        return result, None, time.perf_counter() - start


def compile_loop(
    loop: ct.InputOutputSystem, backend: CompiledBackend = "auto"
) -> CompiledLoop:
    """Fuse and compile a loop (cached by content).

    Parameters
    ----------
    loop : control.InputOutputSystem
        A :func:`~zdcontrol.closed_loop` result, a hand-wired
        :func:`control.interconnect` of zdcontrol and linear python-control
        blocks, or a single such block.
    backend : {"auto", "python", "numba", "compiled"}, default "auto"
        ``"numba"`` compiles with numba, ``"python"`` generates plain Python
        code; ``"auto"`` and ``"compiled"``: numba when it is installed.

    Returns
    -------
    CompiledLoop
        The same object for the same content and backend on later calls; a
        new one once the loop has changed.

    Raises
    ------
    ModelError
        If a block cannot be fused (the message names it and says why) or
        the loop has an algebraic loop.
    ArgumentError
        For an unknown backend, or ``"numba"`` without numba.
    ArgumentTypeError
        If ``loop`` is not a python-control system.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> compiled = compile_loop(loop, backend="python")
    >>> compiled.state_labels, compiled.backend
    (['plant_x1', 'plant_x2', 'plant_x3', 'plant_x4'], 'python')
    >>> compile_loop(loop, backend="python") is compiled
    True
    """
    signature_of(loop)  # a python-control system, or a typed error
    name: Literal["auto", "python", "numba", "compiled"] = backend
    if backend not in ("auto", "python", "numba", "compiled"):
        jit_for(backend if isinstance(backend, str) else repr(backend))
    compiled, reason, _ = compiled_for(
        loop, "compiled" if name == "auto" else name, runs=0
    )
    if compiled is None:
        raise ModelError(
            f"cannot compile {loop.name}: {reason}; simulate it with backend='control'"
        )
    return compiled
