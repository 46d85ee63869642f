"""Many simulations of one loop: :func:`simulate_many`.

The loop is compiled once (:func:`~zdcontrol.compiled.compile_loop`); the
runs, one per initial state and/or parameter set, are split into chunks that
any :class:`concurrent.futures.Executor` executes (a process pool, or a
``dask.distributed`` client's ``get_executor()``). Workers receive the
picklable :class:`~zdcontrol.compiled.CompiledLoop` (its generated source, not
the python-control objects) and load numba's on-disk cache; results come back
in the order of the inputs and equal those of serial runs.
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed

import control as ct
import numpy as np

from .compiled import FallbackWarning, _compiled
from .exceptions import SimulationError, SingularityError
from .simulate import _inputs, _timepts, initial_state, simulate

__all__ = ["simulate_many"]


def _as_list(value, name: str) -> list | None:
    if value is None or isinstance(value, Mapping):
        return None
    if isinstance(value, np.ndarray) and value.ndim == 2:
        return list(value)
    if isinstance(value, Sequence) and not isinstance(value, str):
        return list(value)
    raise ValueError(f"{name} must be a sequence (one entry per run), got {value!r}")


def _run_chunk(compiled, timepts, U, tasks, method, rtol, atol, kwargs):
    """Worker: integrate each ``(index, x0, p)``; errors come back as values."""
    out = []
    for index, x0, p in tasks:
        start = time.perf_counter()
        try:
            X, Y = compiled.integrate(timepts, x0, p, U, method, rtol, atol, **kwargs)
        except (SingularityError, SimulationError) as exc:
            out.append((index, None, None, exc, 0.0))
            continue
        out.append((index, X, Y, None, time.perf_counter() - start))
    return out


class _Progress:
    """tqdm when it is installed, else a counter on stderr."""

    def __init__(self, total: int, enabled: bool):
        self.total, self.done, self.bar = total, 0, None
        self.enabled = enabled
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc="simulate_many", unit="run")

    def update(self, n: int):
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.enabled:
            sys.stderr.write(f"\rsimulate_many: {self.done}/{self.total} runs")
            sys.stderr.flush()

    def close(self):
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            sys.stderr.write("\n")


def _combine(responses: list) -> ct.TimeResponseData:
    failed = [i for i, r in enumerate(responses) if isinstance(r, Exception)]
    if failed:
        raise ValueError(
            f"cannot combine the runs: runs {failed} failed (use combine=False "
            "with errors='return' to inspect them)"
        )
    first = responses[0]
    return ct.TimeResponseData(
        first.time,
        np.stack([r.outputs for r in responses], axis=1),
        np.stack([r.states for r in responses], axis=1),
        np.stack([r.inputs for r in responses], axis=1),
        issiso=False,
        output_labels=first.output_labels,
        state_labels=first.state_labels,
        input_labels=first.input_labels,
        title=first.title,
        sysname=first.sysname,
        multi_trace=True,
        trace_labels=[f"run {i}" for i in range(len(responses))],
    )


def simulate_many(
    loop: ct.InputOutputSystem,
    timepts,
    X0s=None,
    params=None,
    executor: Executor | int | None = None,
    progress: bool = True,
    inputs=0,
    method: str = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    combine: bool = False,
    errors: str = "raise",
    chunksize: int | None = None,
    jit: bool | None = None,
    **kwargs,
) -> list | ct.TimeResponseData:
    """Simulate one loop from many initial states and/or parameter sets.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (see :func:`~zdcontrol.simulate`).
    timepts : array_like
        Increasing sample times, shared by all runs.
    X0s : sequence, optional
        One initial state per run (each a dict or a vector, as ``X0`` of
        :func:`~zdcontrol.simulate`); None: the default state for every run.
    params : mapping or sequence of mappings, optional
        One parameter set for all runs, or one per run. When both ``X0s``
        and ``params`` are sequences they must have the same length (run
        ``i`` uses ``X0s[i]`` and ``params[i]``).
    executor : concurrent.futures.Executor or int, optional
        Where to run: None runs serially in this process; an int ``n``
        creates (and shuts down) a :class:`~concurrent.futures.ProcessPoolExecutor`
        with ``n`` workers; any Executor is used as it is.
    progress : bool, default True
        Show a progress bar (tqdm when installed, else a counter on stderr).
    inputs : float, array_like or dict, default 0
        Loop inputs, shared by all runs (as :func:`~zdcontrol.simulate`).
    method : str, default "LSODA"
        Solver method.
    rtol, atol : float
        Solver tolerances.
    combine : bool, default False
        Return one multi-trace :class:`control.TimeResponseData` (outputs of
        shape ``(noutputs, nruns, ntimes)``) instead of a list.
    errors : {"raise", "return"}, default "raise"
        On a failed run, raise its :class:`~zdcontrol.SingularityError` /
        :class:`~zdcontrol.SimulationError` (the first one, in run order),
        or put the exception in the list in place of the response.
    chunksize : int, optional
        Runs per task sent to the executor (default: ``nruns // 50``, at
        least 1, i.e. about 50 tasks).
    jit : bool, optional
        Use numba (default: when installed).
    **kwargs
        More solver keywords (as :func:`~zdcontrol.simulate`).

    Returns
    -------
    list of control.TimeResponseData, or control.TimeResponseData
        In the order of the runs; each response has ``backend``,
        ``compile_time`` (the loop's compilation cost, on the first response
        only, else 0.0) and ``integration_time`` attributes.

    Raises
    ------
    ValueError
        On inconsistent run lists, an unknown ``errors`` value, or
        ``combine=True`` with failed runs (``errors="return"``).
    ModelError
        For bad initial states, inputs or parameter names.
    SingularityError, SimulationError
        With ``errors="raise"``, from the first failed run.

    Warns
    -----
    FallbackWarning
        When the loop cannot be compiled: the runs then go serially through
        the python-control backend.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> runs = zd.simulate_many(loop, np.linspace(0, 1, 11),
    ...                         X0s=[{"x1": 0.1}, {"x1": -0.1}],
    ...                         progress=False, jit=False)
    >>> [float(r.states[0, 0]) for r in runs]
    [0.1, -0.1]
    """
    if errors not in ("raise", "return"):
        raise ValueError(f"errors must be 'raise' or 'return', got {errors!r}")
    x_list, p_list = _as_list(X0s, "X0s"), _as_list(params, "params")
    if x_list is not None and p_list is not None and len(x_list) != len(p_list):
        raise ValueError(f"X0s has {len(x_list)} entries but params has {len(p_list)}")
    nruns = len(x_list if x_list is not None else p_list or [None])
    x_list = x_list if x_list is not None else [None] * nruns
    p_list = p_list if p_list is not None else [params] * nruns
    T = _timepts(timepts)
    x0s = [initial_state(loop, x0) for x0 in x_list]
    U = _inputs(loop, T, inputs)

    compiled, reason, spent = _compiled(loop, jit)
    if compiled is None:
        warnings.warn(
            f"simulate_many: cannot compile {loop.name} ({reason}); running the "
            "runs serially with python-control",
            FallbackWarning,
            stacklevel=2,
        )
        options = (method, rtol, atol, kwargs)
        return _serial_control(
            loop, T, x0s, p_list, U, options, combine, errors, progress
        )

    Uarr = compiled.input_array(T, U)
    pvecs = [compiled.param_vector(p) for p in p_list]
    tasks = [(i, x0s[i], pvecs[i]) for i in range(nruns)]
    size = chunksize or max(1, nruns // 50)
    chunks = [tasks[i : i + size] for i in range(0, nruns, size)]
    options = (method, rtol, atol, kwargs)
    results: list = [None] * nruns
    bar = _Progress(nruns, progress)
    own = isinstance(executor, int)
    pool = ProcessPoolExecutor(executor) if own else executor
    try:
        if pool is None:
            for chunk in chunks:
                _store(results, _run_chunk(compiled, T, Uarr, chunk, *options), bar)
        else:
            futures = [
                pool.submit(_run_chunk, compiled, T, Uarr, chunk, *options)
                for chunk in chunks
            ]
            for future in as_completed(futures):
                _store(results, future.result(), bar)
    finally:
        bar.close()
        if own:
            pool.shutdown()

    responses: list = []
    for index, X, Y, error, elapsed in results:
        if error is None:
            responses.append(compiled.response(T, X, Y, Uarr, p_list[index], elapsed))
        elif errors == "raise":
            raise error
        else:
            responses.append(error)
    first = next((r for r in responses if isinstance(r, ct.TimeResponseData)), None)
    if first is not None:
        first.compile_time = spent
    return _combine(responses) if combine else responses


def _store(results, chunk, bar):
    for item in chunk:
        results[item[0]] = item
    bar.update(len(chunk))


def _serial_control(loop, T, x0s, p_list, U, options, combine, errors, progress):
    responses: list = []
    method, rtol, atol, kwargs = options
    bar = _Progress(len(x0s), progress)
    try:
        for x0, p in zip(x0s, p_list, strict=True):
            try:
                responses.append(
                    simulate(loop, T, x0, U, method, rtol, atol, "control", p, **kwargs)
                )
            except (SingularityError, SimulationError) as exc:
                if errors == "raise":
                    raise
                responses.append(exc)
            bar.update(1)
    finally:
        bar.close()
    return _combine(responses) if combine else responses
