"""The one scipy driver: a solver of ``scipy.integrate``, stepped, sampled, stopped.

:func:`integrate` steps one of scipy's :class:`~scipy.integrate.OdeSolver`
classes (``RK45``, ``RK23``, ``DOP853``, ``Radau``, ``BDF``, ``LSODA``)
exactly as :func:`scipy.integrate.solve_ivp` does with ``t_eval`` (the same
steps, the same dense output evaluated on the same slices of the sample
times, so the same numbers), and adds what a run of zdcontrol needs:

- a right-hand side ends the run by raising :class:`Stop` (a guard, a
  non-finite value): the samples reached before it are kept, nothing is
  integrated twice;
- the divergence bound on the states is an event located on the dense
  output (``brentq`` to the round-off of the time, as ``solve_ivp``'s events);
- at most ``max_steps`` steps.

Both the python-control backend and the fused backend integrate through it
(the fused backend's ``method="LSODA"`` runs ODEPACK through
:func:`scipy.integrate.odeint` and continues here after a stop, see
:mod:`zdcontrol.sim.fused_run`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.integrate
from scipy.optimize import brentq

from ..base.outcome import Code

__all__ = ["SCIPY_METHODS", "DriverResult", "Stop", "integrate"]

#: The scipy methods (``solve_ivp``'s names).
SCIPY_METHODS: tuple[str, ...] = ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")


#: Methods that take the analytic Jacobian.
JACOBIAN_METHODS = ("Radau", "BDF", "LSODA")


_EPS = np.finfo(float).eps


class Stop(Exception):
    """Raised by a right-hand side to end the run.

    Parameters
    ----------
    code : Code
        Why (``SINGULAR``, ``NONFINITE``...).
    t : float
        When.
    x : array_like
        The state it was evaluated at.
    detail : int, default -1
        A guard index, or the index of a state.
    error : Exception, optional
        The error describing it, when the right-hand side has one (the
        python-control backend's blocks raise their own).
    """

    def __init__(self, code, t, x, detail=-1, error=None):
        super().__init__(int(code), float(t))
        self.code = int(code)
        self.t = float(t)
        self.x = np.array(x, dtype=float)
        self.detail = int(detail)
        self.error = error


@dataclass
class DriverResult:
    """The end of a driven run.

    Attributes
    ----------
    X : numpy.ndarray
        ``(n, N)`` samples; NaN where not reached.
    reached : int
        How many samples were written (a prefix of the sample times).
    code : int
        A :class:`~zdcontrol.base.outcome.Code`.
    t_stop : float
        The last sample time for OK, else the time of the stop.
    x_stop : numpy.ndarray
        The state there.
    detail : int
        From the :class:`Stop`, or the state that left the bound.
    error : Exception or None
        From the :class:`Stop`.
    message : str
        scipy's message for a solver failure.
    steps : int
        Steps taken.
    """

    X: np.ndarray
    reached: int
    code: int
    t_stop: float
    x_stop: np.ndarray
    detail: int = -1
    error: Exception | None = None
    message: str = ""
    steps: int = 0


def _gap(x, bound) -> float:
    """``bound - max |x|``; minus infinity for a NaN state."""
    top = float(np.max(np.abs(x))) if x.size else 0.0
    return bound - top if top == top else -math.inf


def integrate(
    fun,
    jac,
    T: np.ndarray,
    x0: np.ndarray,
    method: str,
    rtol: float,
    atol: float,
    extra: dict,
    bound: float = math.inf,
    max_steps: int = 100_000,
) -> DriverResult:
    """Integrate ``dx/dt = fun(t, x)`` with a scipy solver and sample it at ``T``.

    Parameters
    ----------
    fun : callable
        ``fun(t, x) -> dx/dt``; raises :class:`Stop` to end the run.
    jac : callable or None
        ``jac(t, x)``, for the implicit methods.
    T : numpy.ndarray
        Increasing sample times; the run starts at ``T[0]`` from ``x0``.
    x0 : numpy.ndarray
        Initial state.
    method : str
        One of :data:`SCIPY_METHODS`.
    rtol, atol : float
        Tolerances.
    extra : dict
        ``first_step``, ``max_step``, ``min_step`` (for every method a step
        below it stops the run; LSODA also passes it to ODEPACK as ``hmin``).
    bound : float, default inf
        Divergence bound on the states (an event).
    max_steps : int, default 100000
        The step limit.

    Returns
    -------
    DriverResult

    Examples
    --------
    ``dx/dt = x`` from 1 leaves the bound 100 at ``ln 100``:

    >>> T = np.linspace(0.0, 10.0, 11)
    >>> res = integrate(lambda t, x: x, None, T, np.array([1.0]), "RK45",
    ...                 1e-10, 1e-12, {}, bound=100.0)
    >>> int(res.code), round(res.t_stop, 8), res.reached
    (1, 4.60517019, 5)
    """
    n, N = x0.size, T.size
    X = np.full((n, N), np.nan)
    t0, tf = float(T[0]), float(T[-1])
    options = dict(extra)
    # ODEPACK's hmin only bounds LSODA's steps from below (it keeps stepping
    # at hmin): the driver stops a step below min_step for every method
    min_step = options.get("min_step", 0.0)
    if method != "LSODA":
        options.pop("min_step", None)
    if method in JACOBIAN_METHODS and jac is not None:
        options["jac"] = jac
    finite = math.isfinite(bound)
    i = 0
    steps = 0
    g = _gap(x0, bound) if finite else math.inf
    if g <= 0:
        X[:, 0] = x0
        return DriverResult(X, 1, int(Code.DIVERGED), t0, x0.copy(), _top(x0))
    solver_class = getattr(scipy.integrate, method)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solver = solver_class(
                fun, t0, x0, tf, rtol=rtol, atol=atol, vectorized=False, **options
            )
            while True:
                if steps >= max_steps:
                    return _stopped(X, i, x0, Code.STEP_CAP, solver.t, solver.y, steps)
                message = solver.step()
                steps += 1
                if solver.status == "failed":
                    result = _stopped(
                        X, i, x0, Code.STEP_FAILURE, solver.t, solver.y, steps
                    )
                    result.message = str(message)
                    return result
                t_old, t, y = solver.t_old, solver.t, solver.y
                if t <= t_old and solver.status == "running":
                    # the step is below the round-off of the time (ODEPACK
                    # then returns without moving)
                    result = _stopped(X, i, x0, Code.STEP_FAILURE, t, y, steps)
                    result.message = "the step fell below the round-off of the time"
                    return result
                if t - t_old < min_step and t < tf:
                    result = _stopped(X, i, x0, Code.STEP_FAILURE, t_old, y, steps, 1)
                    result.message = f"the step fell below min_step = {min_step:g}"
                    return result
                sol = None
                crossed = False
                if finite:
                    g_new = _gap(y, bound)
                    if g >= 0 and g_new <= 0:
                        sol = solver.dense_output()
                        if math.isinf(g_new):
                            t = float(t)
                        else:
                            t = brentq(
                                lambda s, sol=sol: _gap(sol(s), bound),
                                t_old,
                                t,
                                xtol=4 * _EPS,
                                rtol=4 * _EPS,
                            )
                        y = sol(t)
                        crossed = True
                    g = g_new
                i_new = int(np.searchsorted(T, t, side="right"))
                if i_new > i:
                    if sol is None:
                        sol = solver.dense_output()
                    X[:, i:i_new] = sol(T[i:i_new])
                    i = i_new
                if crossed:
                    if not np.all(np.isfinite(y)):
                        return _stopped(X, i, x0, Code.NONFINITE, t, y, steps)
                    return _stopped(X, i, x0, Code.DIVERGED, t, y, steps, _top(y))
                if solver.status == "finished":
                    return DriverResult(X, i, int(Code.OK), tf, y.copy(), steps=steps)
    except Stop as stop:
        result = _stopped(X, i, x0, stop.code, stop.t, stop.x, steps, stop.detail)
        result.error = stop.error
        return result


def _top(x) -> int:
    return int(np.argmax(np.abs(x))) if np.size(x) else -1


def _stopped(X, reached, x0, code, t, x, steps, detail=-1) -> DriverResult:
    if reached == 0:
        X[:, 0] = x0
        reached = 1
    return DriverResult(
        X, reached, int(code), float(t), np.array(x, dtype=float), detail, steps=steps
    )
