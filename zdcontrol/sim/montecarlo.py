"""Monte Carlo runs of one loop, summarized: :func:`monte_carlo`.

A Monte Carlo study (parameter uncertainty, random initial states) needs
10⁴–10⁶ runs and a table, not 10⁶ trajectories. :func:`monte_carlo` plans the
runs like every entry point (:mod:`zdcontrol.sim.plan`), runs them in chunks
(the batch kernels by default, :mod:`zdcontrol.sim.execute` wherever the
executor says) and keeps, per run, one row of a pandas DataFrame: the
sampled parameters and initial state, the status and stop time, and the
tracking metrics (IAE, ISE, ``max |e|`` after the transient, peak ``|u|``,
convergence time). Each chunk is summarized where it ran, and only its
error and control are kept, so the peak memory is bounded by ``chunksize``,
not by the number of runs. Failed runs (diverged, singular, solver failure)
are rows with their status and time and NaN metrics, never lost runs;
``keep=k`` keeps the first ``k`` trajectories in ``df.attrs["trajectories"]``.

:func:`uncertain_params` samples parameters uniformly within ``±spread`` of
their nominal values, seeded.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Mapping, Sequence
from functools import partial

import control as ct
import numpy as np

from ..base.validation import check_int, check_real, override_values
from ..exceptions import ArgumentTypeError, MissingDependencyError
from .backends.choice import choose
from .engine import check_threads, output_rows
from .execute import Progress, chunk_of, execute
from .options import MAX_STEPS, Method
from .plan import plan_call
from .response import Runs, responses
from .signature import signature_of, state_index
from .simulate import Backend

__all__ = ["METRICS", "monte_carlo", "summarize", "uncertain_params"]

#: The metric columns of :func:`monte_carlo`, after ``status`` and ``t_stop``.
METRICS = ("iae", "ise", "max_error", "peak_u", "convergence_time")


def _pandas():
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - pandas is in the test extra
        raise MissingDependencyError(
            "monte_carlo returns a pandas DataFrame: install pandas "
            "(pip install zdcontrol[tables])"
        ) from exc
    return pd


def uncertain_params(
    loop: ct.InputOutputSystem,
    n: int,
    *,
    spread: float = 0.2,
    names: Sequence[str] | None = None,
    seed: int = 0,
):
    """Sample parameter sets uniformly within ``±spread`` of the nominal values.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop whose (plant) parameters are sampled; the nominal values
        are the loop's defaults (:attr:`~zdcontrol.CompiledLoop.param_defaults`).
    n : int
        Number of parameter sets, >= 1.
    spread : float, default 0.2
        Relative half-width: each parameter ``p`` is uniform in ``[p (1 -
        spread), p (1 + spread)]`` (0 <= spread < 1).
    names : list of str, optional
        The parameters to sample (default: all of the loop's); the others
        keep their nominal values and get no column.
    seed : int, default 0
        Seed of :func:`numpy.random.default_rng`.

    Returns
    -------
    pandas.DataFrame
        ``n`` rows, one column per sampled parameter; pass it as ``params``
        to :func:`monte_carlo`.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a bad ``n``, ``spread`` or ``seed``, or an unknown name.

    Examples
    --------
    The parameters are a block's (a plant's, or a whole loop's):

    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint().to_iosys()
    >>> df = uncertain_params(plant, 1000, names=["K_s", "J_l"], seed=1)
    >>> list(df.columns), len(df)
    (['K_s', 'J_l'], 1000)
    >>> bool(df["K_s"].between(0.8 * 1.61, 1.2 * 1.61).all())
    True
    """
    pd = _pandas()
    n = check_int(n, "n", low=1)
    spread = check_real(spread, "spread", low=0.0, high=1.0, high_open=True)
    seed = check_int(seed, "seed", low=0)
    sig = signature_of(loop)
    defaults = {k: float(v) for k, v in sig.param_values.items()}
    if names is None:
        names = list(defaults)
    elif isinstance(names, str) or not isinstance(names, Sequence):
        raise ArgumentTypeError(
            f"names must be a list of parameter names, got {type(names).__name__}"
        )
    nominal = override_values(
        defaults,
        {k: defaults.get(k, 0.0) for k in names},
        f"the parameters of {loop.name}",
    )
    rng = np.random.default_rng(seed)
    factors = rng.uniform(1.0 - spread, 1.0 + spread, (n, len(names)))
    return pd.DataFrame({k: nominal[k] * factors[:, j] for j, k in enumerate(names)})


def summarize(result, t_transient: float, tol: float) -> dict:
    """Per-run metrics of a chunk of runs (:class:`~zdcontrol.sim.response.Runs`).

    Parameters
    ----------
    result : zdcontrol.sim.response.Runs
        Its stored outputs must start with the error and the control.
    t_transient : float
        Start of the window of ``max_error``.
    tol : float
        Threshold of the convergence time.

    Returns
    -------
    dict of str to numpy.ndarray
        ``status``, ``t_stop``, ``method``, ``message`` and :data:`METRICS`
        (NaN for the runs that did not finish).
    """
    t = result.timepts
    E, Uc = result.outputs[:, 0, :], result.outputs[:, 1, :]
    ok = np.array([s == "ok" for s in result.status], dtype=bool)
    absE = np.abs(E)
    dt = np.diff(t)
    iae = np.sum(0.5 * (absE[:, 1:] + absE[:, :-1]) * dt, axis=1)
    ise = np.sum(0.5 * (E[:, 1:] ** 2 + E[:, :-1] ** 2) * dt, axis=1)
    window = t >= t_transient
    max_error = np.max(absE[:, window], axis=1)
    peak_u = np.max(np.abs(Uc), axis=1)
    above = absE > tol
    last = np.where(
        above.any(axis=1), t.size - 1 - np.argmax(above[:, ::-1], axis=1), -1
    )
    conv = np.where(
        last < 0,
        t[0],
        np.where(last == t.size - 1, np.inf, t[np.minimum(last + 1, t.size - 1)]),
    )
    out = {
        "status": np.array(result.status, dtype=object),
        "t_stop": np.asarray(result.t_stop, dtype=float),
        "method": np.array(result.methods, dtype=object),
        "message": np.array([str(e or "") for e in result.errors], dtype=object),
    }
    for name, values in zip(METRICS, (iae, ise, max_error, peak_u, conv), strict=True):
        out[name] = np.where(ok, values, np.nan)
    return out


def _summary(runs: Runs, chunk, *, t_transient, tol, rows, sig):
    """Worker: a chunk's summary, and its trajectories when it keeps them all."""
    kept = None
    if chunk.outputs is None:
        kept = responses(sig, runs, chunk.params)
        runs.outputs = runs.outputs[:, rows, :]
    return summarize(runs, t_transient, tol), kept


def monte_carlo(
    loop: ct.InputOutputSystem,
    timepts,
    initial_states=None,
    params=None,
    *,
    executor=None,
    keep: int = 0,
    inputs=0,
    X0s=None,
    backend: Backend = "auto",
    method: Method = "auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    solver_kwargs: Mapping[str, float] | None = None,
    divergence_bound: float | None = None,
    max_steps: int = MAX_STEPS,
    t_transient: float | None = None,
    tol: float = 1e-3,
    error: str = "e",
    control: str = "u",
    chunksize: int = 1000,
    threads: int | None = None,
    progress: bool = False,
):
    """Run one loop many times and return one row of metrics per run.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (as for :func:`~zdcontrol.simulate`).
    timepts : array_like
        Increasing sample times shared by the runs.
    initial_states : list, array or DataFrame, optional
        One initial state per run: a list of dicts or vectors (as
        :func:`~zdcontrol.initial_state`), an ``(nruns, nstates)`` array, or
        a DataFrame whose columns are state names; None: the default state.
    params : mapping, list of mappings or DataFrame, optional
        One parameter set for all runs, one per run, or a DataFrame whose
        columns are parameter names (as from :func:`uncertain_params`).
    executor : None, int, concurrent.futures.Executor or dask Client
        Where the chunks run (as :func:`~zdcontrol.simulate_many`; never how:
        every executor gives the serial table): None runs them here, on
        ``threads`` threads; an int, a process pool of that many workers; an
        Executor runs them as its tasks; a dask ``Client`` on its cluster,
        the backend sent to each worker once. Each chunk is summarized where
        it ran.
    keep : int, default 0
        Keep the first ``keep`` runs' trajectories (python-control responses
        with an ``outcome``; a failed run's stops before its stop time) in
        ``df.attrs["trajectories"]``.
    inputs : float, array_like or dict, default 0
        Loop inputs shared by the runs.
    X0s : optional
        Alias of ``initial_states``.
    backend : {"auto", "python", "numba", "control", "compiled"}, default "auto"
        As :func:`~zdcontrol.simulate`.
    method : str, default "auto"
        As :func:`~zdcontrol.simulate_many` (the batch engine by default).
    rtol, atol, solver_kwargs, divergence_bound, max_steps
        As :func:`~zdcontrol.simulate`.
    t_transient : float, optional
        Start of the window of ``max_error`` (default: the middle of the
        horizon).
    tol : float, default 1e-3
        Threshold of ``convergence_time`` (first time after which ``|e| <=
        tol`` until the end; inf when the last sample is above it).
    error, control : str, default "e", "u"
        The output names of the tracking error and of the control input.
    chunksize : int, default 1000
        Runs per chunk (per task with an executor); peak memory grows with
        it (times the chunks in flight: ``threads``, or the executor's
        workers), not with the number of runs.
    threads : int, optional
        Threads for the in-process runs (default: one per core; the numba
        kernels release the GIL).
    progress : bool, default False
        Report progress (tqdm when installed, else stderr) per chunk.

    Returns
    -------
    pandas.DataFrame
        One row per run, in run order: ``run``, the sampled parameters (the
        columns of ``params``, or the names overridden per run), the initial
        state (``<state>(0)``, when ``initial_states`` is given), ``status``
        (``"ok"``, ``"diverged"``, ``"singular"``, ``"solver failure"``),
        ``t_stop``, ``method`` (the integrator of the run: ``"adams"``,
        ``"dopri5"``, ``"LSODA"``...), ``message``
        and :data:`METRICS` (``iae``, ``ise``, ``max_error``, ``peak_u``,
        ``convergence_time``; NaN for failed runs).

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For bad arguments (those of every entry point, checked by the run
        plan; negative ``keep``, unknown output names...).
    ModelError
        For a kernel method on a loop that cannot be fused.

    See Also
    --------
    simulate_many : The runs' trajectories.
    uncertain_params : Seeded parameter samples around the defaults.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, [10] * 4),
    ...                       zd.reference("pi*sin(t)/4 + pi/4", 4))
    >>> P = zd.uncertain_params(loop, 20, names=["K_s", "J_l", "m"], seed=2)
    >>> df = zd.monte_carlo(loop, np.linspace(0, 10, 1001), params=P, keep=2)
    >>> len(df), sorted(set(df["status"])), len(df.attrs["trajectories"])
    (20, ['ok'], 2)
    >>> bool((df["max_error"] > 1e-3).all())  # the law is designed for nominal values
    True
    >>> nominal = zd.monte_carlo(loop, np.linspace(0, 10, 1001))
    >>> bool(nominal["max_error"].iloc[0] < 1e-6)
    True
    """
    pd = _pandas()
    keep = check_int(keep, "keep", low=0)
    chunksize = check_int(chunksize, "chunksize", low=1)
    tol = check_real(tol, "tol", low=0.0, low_open=True)
    plan = plan_call(loop, timepts, locals())
    sig, T = plan.signature, plan.timepts
    rows = output_rows(sig.output_labels, [error, control])
    if t_transient is None:
        t_transient = 0.5 * (T[0] + T[-1])
    t_transient = check_real(t_transient, "t_transient", low=T[0], high=T[-1])
    threads = check_threads(threads, plan)
    chosen, plan, _ = choose(plan, loop)
    nruns = plan.nruns
    bounds = [0, min(keep, nruns)] if keep else [0]
    bounds += [*range(bounds[-1] + chunksize, nruns, chunksize), nruns]
    parts = [
        chunk_of(plan, a, b, None if a < keep else rows, a < keep)
        for a, b in itertools.pairwise(bounds)
        if b > a
    ]
    post = partial(_summary, t_transient=t_transient, tol=tol, rows=rows, sig=sig)
    bar = Progress(nruns, bool(progress), "monte_carlo")
    try:
        results = execute(
            chosen,
            parts,
            plan.executor,
            post=post,
            threads=threads if threads is not None else (os.cpu_count() or 1),
            progress=bar,
        )
    finally:
        bar.close()

    columns: dict = {"run": np.arange(nruns)}
    for name in _param_columns(sig, params, plan):
        columns[name] = np.array(
            [p.get(name, sig.param_values[name]) for p in plan.params]
        )
    for i in _state_columns(sig, initial_states if X0s is None else X0s):
        columns[f"{sig.state_labels[i]}(0)"] = plan.initial_states[:, i]
    for key in ("status", "t_stop", "method", "message", *METRICS):
        columns[key] = np.concatenate([part[0][key] for part in results])
    df = pd.DataFrame(columns)
    df.attrs["trajectories"] = [r for part in results if part[1] for r in part[1]]
    df.attrs["t_transient"] = float(t_transient)
    df.attrs["tol"] = float(tol)
    return df


def _param_columns(sig, params, plan) -> list:
    """The sampled parameters: a DataFrame's columns, or the names set per run."""
    if params is None or isinstance(params, Mapping):
        return []
    if hasattr(params, "columns"):
        return [str(c) for c in params.columns]
    names = {k for p in plan.params for k in p}
    return [k for k in sig.params if k in names]


def _state_columns(sig, states) -> list:
    """The initial-state columns: a DataFrame's states, or every state."""
    if states is None:
        return []
    if hasattr(states, "columns"):
        return [state_index(sig, c) for c in states.columns]
    return list(range(sig.nstates))
