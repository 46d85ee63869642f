"""One entry point to simulate a loop: :func:`simulate`."""

from __future__ import annotations

import time
from collections.abc import Mapping

import control as ct
import numpy as np

from .exceptions import ModelError, SimulationError

__all__ = ["initial_state", "simulate"]

BACKENDS = ("auto", "compiled", "control")


def _subsystems(loop):
    return getattr(loop, "syslist", [loop])


def initial_state(loop: ct.InputOutputSystem, X0=None) -> np.ndarray:
    """Build a loop's initial state vector from a dict of names.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The (interconnected) system.
    X0 : dict, array_like or None
        ``None``: every block's default (``x0`` attribute when it has one,
        else 0). A dict maps state names to values: full loop names
        (``plant_x1``) or, when unambiguous, the block's own names (``x1``,
        ``u``); missing states take their default. Anything else is passed
        through as python-control's ``X0``.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    ModelError
        For a state name that is unknown or ambiguous.

    Examples
    --------
    The ZGD controller's state ``u`` starts at its ``u0``:

    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> ctrl = zd.zgd_controller(plant, 10, eta=1e-5, u0=0.5)
    >>> loop = zd.closed_loop(plant, ctrl, zd.reference("sin(t)", 4))
    >>> loop.state_labels
    ['plant_x1', 'plant_x2', 'plant_x3', 'plant_x4', 'zgd_u']
    >>> initial_state(loop)
    array([0. , 0. , 0. , 0. , 0.5])
    >>> initial_state(loop, {"x1": 0.1, "zgd_u": 0.0})
    array([0.1, 0. , 0. , 0. , 0. ])
    >>> initial_state(loop, {"x9": 1.0})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ModelError: unknown state 'x9' in X0; ...
    """
    labels = list(loop.state_labels)
    defaults = np.zeros(len(labels))
    short: dict[str, list[int]] = {}
    delim = ct.config.defaults.get("iosys.state_name_delim", "_")
    offset = 0
    for sub in _subsystems(loop):
        sub_defaults = getattr(sub, "x0", {}) or {}
        for j, lab in enumerate(sub.state_labels):
            idx = offset + j
            if sub is not loop:
                short.setdefault(lab, []).append(idx)
            if lab in sub_defaults:
                defaults[idx] = sub_defaults[lab]
        offset += sub.nstates
    if sub is not loop and offset != len(labels):
        raise ModelError("cannot map the loop's states to its blocks")
    if X0 is None:
        return defaults
    if not isinstance(X0, Mapping):
        x = np.asarray(X0, dtype=float).reshape(-1)
        if x.size != len(labels):
            raise ModelError(
                f"X0 has {x.size} entries but the loop has {len(labels)} states "
                f"{labels}"
            )
        return x
    x = defaults.copy()
    for key, value in X0.items():
        if key in labels:
            x[labels.index(key)] = value
        elif key in short and len(short[key]) == 1:
            x[short[key][0]] = value
        elif key in short:
            options = [labels[i] for i in short[key]]
            raise ModelError(f"state name {key!r} is ambiguous: use one of {options}")
        else:
            raise ModelError(
                f"unknown state {key!r} in X0; the loop's states are {labels}"
                f" (with delimiter {delim!r})"
            )
    return x


def _timepts(timepts) -> np.ndarray:
    """Sample times as a float array, checked to be 1-D and increasing."""
    T = np.asarray(timepts, dtype=float)
    if T.ndim != 1 or T.size < 2 or np.any(np.diff(T) <= 0):
        raise ValueError("timepts must be a 1-D increasing array of >= 2 times")
    return T


def _inputs(loop, timepts, inputs):
    n, T = loop.ninputs, len(timepts)
    if n == 0:
        return 0
    if isinstance(inputs, Mapping):
        U = np.zeros((n, T))
        for key, value in inputs.items():
            if key not in loop.input_labels:
                raise ModelError(
                    f"unknown input {key!r}; the loop's inputs are {loop.input_labels}"
                )
            row = value(timepts) if callable(value) else value
            U[loop.input_labels.index(key)] = np.broadcast_to(row, (T,))
        return U
    return inputs


def simulate(
    loop: ct.InputOutputSystem,
    timepts,
    X0=None,
    inputs=0,
    method: str = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    backend: str = "auto",
    params: Mapping[str, float] | None = None,
    **kwargs,
) -> ct.TimeResponseData:
    """Simulate a loop and return python-control's time response.

    Parameters
    ----------
    loop : control.InputOutputSystem
        Typically the result of :func:`~zdcontrol.closed_loop`, or any
        interconnection of zdcontrol and python-control blocks.
    timepts : array_like
        Increasing times; the response is sampled there (the solver's own
        steps are adaptive).
    X0 : dict, array_like or None, optional
        Initial state; see :func:`initial_state`.
    inputs : float, array_like or dict, default 0
        Loop inputs (``d``, ``n[i]``...): anything python-control accepts, or a
        dict of input name to a constant, an array over ``timepts`` or a
        callable of ``timepts``.
    method : str, default "LSODA"
        :func:`scipy.integrate.solve_ivp` method ("LSODA", "RK45", "Radau",
        "BDF", ...). Use "Radau" or "BDF" for stiff loops (ZGD, large eta)
        with the python-control backend. The compiled backends give the
        implicit methods the analytic Jacobian and run "LSODA" in ODEPACK
        (:func:`scipy.integrate.odeint`), which switches to BDF with that
        Jacobian on stiff stretches: for a stiff ZGD loop it is much faster
        than "Radau"/"BDF", whose steps go through SciPy's Python loop
        (``benchmarks/README.md``).
    rtol, atol : float
        Solver tolerances.
    backend : {"auto", "compiled", "control"}, default "auto"
        ``"control"`` uses :func:`control.input_output_response`.
        ``"compiled"`` fuses the loop into one compiled right-hand side with
        its analytic Jacobian (see :mod:`zdcontrol.compiled`; with
        ``method="LSODA"`` it integrates with :func:`scipy.integrate.odeint`)
        and falls back to python-control, with a
        :class:`~zdcontrol.compiled.FallbackWarning` naming the block, for a
        loop holding a block it cannot fuse. ``"compiled"`` uses numba when
        it is installed (the first compilation of a loop then takes a second
        or two, later processes load it from numba's disk cache); ``"auto"``
        is the same compiled backend with plain generated Python code (no
        JIT latency, the better choice for one-off runs; use ``"compiled"``
        or :func:`~zdcontrol.simulate_many` for many runs of one loop).
    params : mapping, optional
        Parameter values passed to the blocks (plant parameters by name).
    **kwargs
        More keywords for :func:`scipy.integrate.solve_ivp` (``max_step``...).

    Returns
    -------
    control.TimeResponseData
        With the loop's signal labels, and the attributes ``backend`` (the
        backend that ran: ``"compiled"`` or ``"control"``), ``compile_time``
        (seconds of compilation spent by this call: 0.0 when the compiled
        loop came from the cache or for python-control) and
        ``integration_time`` (seconds).

    Raises
    ------
    SingularityError
        If a controller reaches a point where its law divides by zero; the
        exception carries ``t`` and ``x``.
    SimulationError
        If the solver fails; the exception carries the last time reached.
    ModelError
        For unknown state or input names, or (compiled backend) unknown
        parameter names or an algebraic loop.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("pi*sin(t)/4 + pi/4", 4))
    >>> resp = zd.simulate(loop, np.linspace(0, 5, 501))
    >>> bool(abs(resp.outputs[2, -1]) < 1e-6)
    True
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {BACKENDS}")
    timepts = _timepts(timepts)
    x0 = initial_state(loop, X0)
    U = _inputs(loop, timepts, inputs)
    if backend in ("auto", "compiled"):
        from .compiled import simulate_compiled

        resp = simulate_compiled(
            loop, timepts, x0, U, method, rtol, atol, params, kwargs, backend
        )
        if resp is not None:
            return resp
    start = time.perf_counter()
    guarded = [s for s in _subsystems(loop) if hasattr(s, "singularity")]
    for block in guarded:
        block.singularity = None
    try:
        resp = ct.input_output_response(
            loop,
            timepts,
            U,
            x0,
            params=dict(params or {}),
            t_eval=timepts,
            solve_ivp_method=method,
            solve_ivp_kwargs={"rtol": rtol, "atol": atol, **kwargs},
            ignore_errors=True,
        )
    except (SimulationError, RuntimeError) as exc:
        _raise_singularity(guarded, exc)
        raise
    _raise_singularity(guarded, None)
    if not resp.success:
        reached = float(resp.time[-1]) if len(resp.time) else float(timepts[0])
        error = SimulationError(
            f"{resp.message} (simulating {loop.name}; last sample reached "
            f"t = {reached:.6g} of {timepts[-1]:.6g})",
            t=reached,
        )
        _raise_singularity(guarded, error)
        raise error
    resp.backend = "control"
    resp.compile_time = 0.0
    resp.integration_time = time.perf_counter() - start
    return resp


def _raise_singularity(blocks, cause):
    for block in blocks:
        pending, block.singularity = block.singularity, None
        if pending is not None:
            raise pending from cause
