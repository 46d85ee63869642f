"""The run plan: every argument of every entry point, checked once.

:func:`make_plan` is called by every entry point (:func:`~zdcontrol.simulate`,
:func:`~zdcontrol.simulate_many`, :func:`~zdcontrol.monte_carlo`, the
engine's :func:`~zdcontrol.sim.engine.run_batch`,
:func:`~zdcontrol.simulate_sampled`, :func:`~zdcontrol.run_loop`), so that
a value is refused, or honoured, the same way everywhere: the loop, the
sample times, the inputs, the initial state(s) and parameter set(s) of the
runs, the backend, the method and solver options, the divergence bound,
``on_failure`` and the executor. Nothing runs before the whole plan is
checked.

The runs are given as a table: one initial state and/or one parameter set
per run, as a list (of dicts or vectors), an ``(nruns, nstates)`` array or a
pandas DataFrame whose columns are names (read by name; a column given
twice, or two names of one state, are refused). :data:`ALIASES` is the one
table of argument aliases (``X0`` for ``initial_state``, ``X0s`` for
``initial_states``), resolved by :func:`alias` in the manner of
python-control's ``_process_param``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from ..base.validation import check_choice, check_int
from ..exceptions import ArgumentError, ArgumentTypeError
from .options import SolverOptions, check_timepts, solver_options
from .response import check_on_failure
from .signature import (
    LoopSignature,
    check_params,
    input_array,
    signature_of,
    state_vector,
)

__all__ = [
    "ALIASES",
    "BACKENDS",
    "PLAN_ARGUMENTS",
    "RunPlan",
    "alias",
    "is_client",
    "make_plan",
    "max_workers",
    "plan_call",
]

#: The backends (see :func:`~zdcontrol.simulate`).
BACKENDS: tuple[str, ...] = ("auto", "python", "numba", "control", "compiled")


#: Argument aliases: the name each entry point documents, and its aliases.
ALIASES: dict[str, tuple[str, ...]] = {
    "initial_state": ("X0",),
    "initial_states": ("X0s",),
}


#: The arguments of an entry point that the run plan checks: each entry point
#: has, in its explicit signature, the ones it documents.
PLAN_ARGUMENTS: tuple[str, ...] = (
    "inputs",
    "initial_state",
    "initial_states",
    "params",
    "backend",
    "method",
    "rtol",
    "atol",
    "solver_kwargs",
    "divergence_bound",
    "max_steps",
    "on_failure",
    "executor",
    "chunksize",
)


#: ``executor=n`` may ask for at most this many worker processes per core.
WORKERS_PER_CORE = 4


@dataclass(frozen=True)
class RunPlan:
    """The checked runs of one call.

    Attributes
    ----------
    signature : LoopSignature
        The loop's names.
    timepts : numpy.ndarray
        ``(N,)`` sample times.
    inputs : numpy.ndarray
        ``(ninputs, N)`` loop inputs, shared by the runs.
    initial_states : numpy.ndarray
        ``(nruns, nstates)``.
    params : tuple of dict
        Each run's parameter overrides by name.
    backend : str
        The backend asked for (one of :data:`BACKENDS`).
    options : SolverOptions
        Method, tolerances, step options, bound and step limit.
    on_failure : {"raise", "return"}
        What a failed run does.
    executor : None, int, Executor or dask Client
        Where the runs go.
    chunksize : int or None
        Runs per task.
    """

    signature: LoopSignature
    timepts: np.ndarray
    inputs: np.ndarray
    initial_states: np.ndarray
    params: tuple
    backend: str
    options: SolverOptions
    on_failure: str
    executor: object = None
    chunksize: int | None = None

    @property
    def nruns(self) -> int:
        """Number of runs."""
        return self.initial_states.shape[0]


def alias(name: str, value, **given):
    """The value of ``name`` given under itself or one of its :data:`ALIASES`.

    Parameters
    ----------
    name : str
        The documented name.
    value : object
        Its value (None when not given).
    **given
        The aliases' values, by alias.

    Returns
    -------
    object

    Raises
    ------
    ArgumentError
        If the value is given twice.

    Examples
    --------
    >>> alias("initial_state", None, X0=[1.0])
    [1.0]
    >>> alias("initial_state", [0.0], X0=[1.0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: give the initial state once: ...
    """
    names = [name] if value is not None else []
    for key, other in given.items():
        if key not in ALIASES[name]:
            raise ArgumentTypeError(f"{key!r} is not an alias of {name!r}")
        if other is not None:
            names.append(key)
            value = other
    if len(names) > 1:
        what = name.replace("_", " ")
        raise ArgumentError(
            f"give the {what} once: {name} or its alias "
            f"{' / '.join(ALIASES[name])}, not both"
        )
    return value


def is_client(obj) -> bool:
    """Whether ``obj`` is a ``dask.distributed`` Client (without importing dask).

    Parameters
    ----------
    obj : object
        Anything (an executor, an int, a Client...).

    Returns
    -------
    bool
        True when ``obj``'s class is ``distributed.Client`` or a subclass;
        dask is not imported to find out.

    Examples
    --------
    >>> is_client(None), is_client(4)
    (False, False)
    """
    return any(
        c.__name__ == "Client" and c.__module__.startswith("distributed")
        for c in type(obj).__mro__
    )


def max_workers() -> int:
    """The most worker processes ``executor=n`` may ask for.

    Returns
    -------
    int
        :data:`WORKERS_PER_CORE` times the cores of this machine.
    """
    return WORKERS_PER_CORE * (os.cpu_count() or 1)


def _executor(executor):
    if executor is None or isinstance(executor, Executor):
        return executor
    if is_client(executor):
        if getattr(executor, "status", "running") in ("closed", "closing"):
            raise ArgumentError(
                "the dask Client is closed; connect a new one (Client(...)) or pass "
                "executor=None"
            )
        return executor
    if isinstance(executor, bool) or not isinstance(executor, int | np.integer):
        raise ArgumentTypeError(
            "executor must be None (serial), a number of worker processes, a "
            "concurrent.futures.Executor or a dask.distributed.Client, got "
            f"{type(executor).__name__} {executor!r}"
        )
    n = check_int(executor, "executor", low=1)
    if n > max_workers():
        raise ArgumentError(
            f"executor={n} worker processes is more than {WORKERS_PER_CORE} per core "
            f"of this machine ({os.cpu_count()} cores); ask for at most "
            f"{max_workers()}, or pass your own Executor"
        )
    return n


def _frame_columns(frame, what: str) -> list:
    columns = list(frame.columns)
    twice = sorted({str(c) for c in columns if columns.count(c) > 1})
    if twice:
        raise ArgumentError(
            f"{what} has the columns {twice} more than once; give each column once"
        )
    return columns


def _is_frame(value) -> bool:
    return hasattr(value, "columns") and hasattr(value, "iloc")


def _state_rows(sig: LoopSignature, value) -> np.ndarray | None:
    """``(nruns, nstates)`` initial states from a run table, or None (default)."""
    if value is None:
        return None
    if isinstance(value, Mapping):
        raise ArgumentTypeError(
            "initial_states must be a list with one initial state per run, got a "
            "dict; for one run use simulate(), or wrap it: [dict]"
        )
    if _is_frame(value):
        columns = _frame_columns(value, "initial_states")
        rows = [
            state_vector(
                sig, dict(zip(columns, row, strict=True)), f"initial state {i}"
            )
            for i, row in enumerate(value.itertuples(index=False, name=None))
        ]
        if not rows:
            raise ArgumentError("initial_states is empty; give one row per run")
        return np.array(rows, dtype=float).reshape(-1, sig.nstates)
    if isinstance(value, np.ndarray):
        if value.ndim != 2:
            raise ArgumentError(
                f"initial_states must be an (nruns, {sig.nstates}) array, got shape "
                f"{value.shape}"
            )
        entries: list = list(value)
    elif isinstance(value, Sequence) and not isinstance(value, str | bytes):
        entries = list(value)
    else:
        raise ArgumentTypeError(
            "initial_states must be a list with one entry per run (a dict or a "
            f"vector each), an (nruns, {sig.nstates}) array or a DataFrame, got "
            f"{type(value).__name__}"
        )
    if not entries:
        raise ArgumentError(
            "initial_states is empty; give one entry per run (or None for the default)"
        )
    rows = [state_vector(sig, x, f"initial state {i}") for i, x in enumerate(entries)]
    return np.array(rows, dtype=float).reshape(-1, sig.nstates)


def _param_rows(sig: LoopSignature, value):
    """Per-run parameter dicts from a run table; a shared dict; or None."""
    if value is None:
        return None, {}
    if isinstance(value, Mapping):
        return None, check_params(sig, value)
    if _is_frame(value):
        columns = _frame_columns(value, "params")
        rows = [
            check_params(sig, dict(zip(columns, row, strict=True)))
            for row in value.itertuples(index=False, name=None)
        ]
    elif isinstance(value, Sequence) and not isinstance(value, str | bytes):
        rows = [check_params(sig, p) for p in value]
    else:
        raise ArgumentTypeError(
            "params must be a dict (one set for all runs), a list of dicts or a "
            f"DataFrame (one per run), got {type(value).__name__}"
        )
    if not rows:
        raise ArgumentError("params is empty; give one parameter set per run")
    return rows, {}


def make_plan(
    loop,
    timepts,
    *,
    inputs=0,
    initial_state=None,
    initial_states=None,
    params=None,
    many: bool = False,
    backend="auto",
    method="LSODA",
    rtol=1e-8,
    atol=1e-10,
    solver_kwargs=None,
    divergence_bound=None,
    max_steps=100_000,
    on_failure="raise",
    executor=None,
    chunksize=None,
) -> RunPlan:
    """Check every argument of a call and plan its runs.

    Parameters
    ----------
    loop : control.InputOutputSystem or LoopSignature
        The loop (or the signature of a compiled one).
    timepts : array_like
        Strictly increasing finite sample times.
    inputs : float, array_like or dict, default 0
        See :func:`zdcontrol.sim.signature.input_array`.
    initial_state : dict, pandas.Series, array_like or None
        One run's initial state (``many=False``).
    initial_states : run table or None
        One initial state per run (``many=True``).
    params : dict, list of dicts, DataFrame or None
        One parameter set (``many=False``: a dict), or a run table.
    many : bool, default False
        Whether the call takes run tables.
    backend, method, rtol, atol, solver_kwargs, divergence_bound, max_steps
        As :func:`~zdcontrol.simulate`.
    on_failure : {"raise", "return"}, default "raise"
        What a failed run does.
    executor : None, int, Executor or dask Client
        Where the runs go (``executor=n`` processes, at most
        :func:`max_workers`).
    chunksize : int, optional
        Runs per task, >= 1.

    Returns
    -------
    RunPlan

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For any bad argument; a closed dask Client; no runs.

    Examples
    --------
    Any python-control system is planned by its names; two runs of an
    oscillator, one from its default state:

    >>> import control as ct
    >>> osc = ct.ss([[0, 1], [-1, 0]], [[0], [1]], [[1, 0]], 0, name="osc")
    >>> plan = make_plan(osc, [0, 1, 2], initial_states=[{"x[0]": 0.1}, None],
    ...                  many=True, method="auto")
    >>> plan.nruns, plan.initial_states[:, 0].tolist(), plan.options.method
    (2, [0.1, 0.0], 'auto')
    """
    sig = loop if isinstance(loop, LoopSignature) else signature_of(loop)
    chosen = check_choice(backend, "backend", BACKENDS)
    failure = check_on_failure(on_failure)
    options = solver_options(
        method, rtol, atol, solver_kwargs, divergence_bound, max_steps
    )
    if chosen == "control" and options.method in ("adams", "dopri5"):
        raise ArgumentError(
            f"method={options.method!r} is a batch kernel of the fused backends; "
            "backend='control' integrates with scipy's methods (e.g. "
            "method='LSODA'), or use backend='auto'"
        )
    T = check_timepts(timepts)
    first = options.solver_kwargs.get("first_step", 0.0)
    if first > T[-1] - T[0]:
        raise ArgumentError(
            f"solver_kwargs['first_step'] = {first:g} is longer than the horizon "
            f"{T[-1] - T[0]:g} of timepts; give a smaller first step or drop it"
        )
    if chunksize is not None:
        chunksize = check_int(chunksize, "chunksize", low=1)
    where = _executor(executor)
    if many:
        X0 = _state_rows(sig, initial_states)
        per_run, shared = _param_rows(sig, params)
    else:
        X0 = state_vector(sig, initial_state).reshape(1, -1)
        per_run, shared = None, check_params(sig, params)
    counts = [len(r) for r in (X0, per_run) if r is not None]
    if len(counts) == 2 and counts[0] != counts[1]:
        raise ArgumentError(
            f"initial_states has {counts[0]} entries but params has {counts[1]}; "
            "give one of each per run"
        )
    nruns = counts[0] if counts else 1
    if X0 is None:
        X0 = np.tile(np.array(sig.defaults, dtype=float), (nruns, 1))
    rows = tuple(per_run) if per_run is not None else (shared,) * nruns
    U = input_array(sig, T, inputs)
    return RunPlan(
        sig,
        T,
        np.ascontiguousarray(U),
        np.ascontiguousarray(X0.reshape(nruns, sig.nstates)),
        rows,
        chosen,
        options,
        failure,
        where,
        chunksize,
    )


def plan_call(loop, timepts, arguments: Mapping[str, object]) -> RunPlan:
    """Plan a call of an entry point from its arguments by name.

    An entry point keeps its explicit signature (for ``help()``, IDEs, and a
    misspelled keyword that is Python's ``TypeError``) and hands its
    arguments here as ``locals()``: this reads those of
    :data:`PLAN_ARGUMENTS` it has, resolves their :data:`ALIASES`, and
    plans run tables (``many=True``) when it takes ``initial_states``.

    Parameters
    ----------
    loop : control.InputOutputSystem or LoopSignature
        The loop.
    timepts : array_like
        Its sample times.
    arguments : mapping
        The entry point's arguments by name (others are ignored).

    Returns
    -------
    RunPlan
        The plan of the call, as :func:`make_plan` makes it.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        As :func:`make_plan`; a value given under a name and its alias.

    Examples
    --------
    An entry point's arguments, its runs given under the alias ``X0s``:

    >>> import control as ct
    >>> lag = ct.nlsys(lambda t, x, u, p: -p["a"] * x + u, None, inputs="u",
    ...                states="x1", outputs="x1", params={"a": 2.0})
    >>> def entry(loop, timepts, initial_states=None, *, X0s=None, rtol=1e-8):
    ...     return plan_call(loop, timepts, locals())
    >>> plan = entry(lag, [0, 1], X0s=[[0.5], [1.0]], rtol=1e-6)
    >>> plan.nruns, plan.options.rtol, plan.initial_states[:, 0].tolist()
    (2, 1e-06, [0.5, 1.0])
    """
    given = {k: arguments[k] for k in PLAN_ARGUMENTS if k in arguments}
    for name, others in ALIASES.items():
        if name in given:
            aliased = {a: arguments[a] for a in others if a in arguments}
            given[name] = alias(name, given[name], **aliased)
    return make_plan(loop, timepts, many="initial_states" in given, **given)
