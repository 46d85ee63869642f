"""Solver options and sample times, checked once for every backend.

:class:`SolverOptions` holds what decides how a loop is integrated (method,
tolerances, the step options, the divergence bound and the step limit);
:func:`solver_options` builds it from the keywords of every entry point, so
that every backend refuses the same bad values with the same message.

The methods (:data:`METHODS`) mean the same on every entry point:

- scipy's: ``"LSODA"`` (ODEPACK; on the fused backends through
  :func:`scipy.integrate.odeint`), ``"RK45"``, ``"RK23"``, ``"DOP853"``,
  ``"Radau"``, ``"BDF"``;
- the batch kernels of the fused backends (:mod:`zdcontrol.sim.kernels`):
  ``"adams"`` (the variable-order Adams methods of LSODE) and ``"dopri5"``
  (Dormand–Prince 5(4));
- ``"auto"``: ``"adams"``, and ``"LSODA"`` for the runs Adams finds stiff or
  that reach its step limit; ``"LSODA"`` for a loop that runs on
  python-control (which cannot run the kernels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..base.validation import (
    check_choice,
    check_int,
    check_mapping,
    check_real,
    check_real_array,
)
from ..exceptions import ArgumentError, ArgumentTypeError

__all__ = [
    "KERNEL_METHODS",
    "METHODS",
    "MIN_INTERVAL",
    "SCIPY_METHODS",
    "SOLVER_KWARGS",
    "Method",
    "SolverOptions",
    "check_timepts",
    "solver_options",
]

Method = Literal[
    "LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF", "adams", "dopri5", "auto"
]


#: scipy's integration methods (those of :func:`scipy.integrate.solve_ivp`).
SCIPY_METHODS: tuple[str, ...] = ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")


#: The batch kernels' methods.
KERNEL_METHODS: tuple[str, ...] = ("adams", "dopri5")


#: Every method (see the module docstring).
METHODS: tuple[str, ...] = (*SCIPY_METHODS, *KERNEL_METHODS, "auto")


#: The accepted ``solver_kwargs`` keys (step-size controls of every method).
SOLVER_KWARGS: tuple[str, ...] = ("first_step", "max_step", "min_step")


#: The default step limit of one run.
MAX_STEPS = 100_000


#: The shortest sample interval (ODEPACK's LSODA stops at the start of an
#: interval below about 1e-150: its norms of the step underflow).
MIN_INTERVAL = 1e-100

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class SolverOptions:
    """How a loop is integrated (checked values).

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    rtol, atol : float
        Positive finite tolerances.
    solver_kwargs : dict
        Step-size options (:data:`SOLVER_KWARGS`), honoured by every method:
        ``min_step`` stops a run whose solver needs a smaller step (as
        ODEPACK's LSODA does), on every integrator.
    divergence_bound : float
        A run stops as diverged when a state or output exceeds it in
        magnitude (``inf``: never).
    max_steps : int
        The most steps of one run, on every method (see :func:`~zdcontrol.simulate`).
    """

    method: str = "LSODA"
    rtol: float = 1e-8
    atol: float = 1e-10
    solver_kwargs: dict = field(default_factory=dict)
    divergence_bound: float = math.inf
    max_steps: int = MAX_STEPS


def solver_options(
    method="LSODA",
    rtol=1e-8,
    atol=1e-10,
    solver_kwargs=None,
    divergence_bound=None,
    max_steps=MAX_STEPS,
) -> SolverOptions:
    """Check the solver keywords of the entry points.

    Parameters
    ----------
    method : str, default "LSODA"
        One of :data:`METHODS`.
    rtol, atol : float
        Tolerances, finite and > 0.
    solver_kwargs : dict, optional
        ``first_step``, ``max_step`` (may be inf), ``min_step``: positive.
    divergence_bound : float, optional
        Positive (None: no bound).
    max_steps : int, default 100000
        The step limit, >= 1.

    Returns
    -------
    SolverOptions

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For an unknown method or option, or a NaN, infinite, non-positive or
        non-real value.

    Examples
    --------
    >>> solver_options(rtol=1e-6).rtol
    1e-06
    >>> solver_options(solver_kwargs={"max_stp": 0.1})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown name 'max_stp' in solver_kwargs; ...
    """
    method = check_choice(method, "method", METHODS)
    rtol = check_real(rtol, "rtol", low=0.0, low_open=True)
    atol = check_real(atol, "atol", low=0.0, low_open=True)
    extra = check_mapping(solver_kwargs, "solver_kwargs", allowed=SOLVER_KWARGS)
    for key, value in extra.items():
        extra[key] = check_real(
            value,
            f"solver_kwargs[{key!r}]",
            low=0.0,
            low_open=True,
            allow_inf=key == "max_step",
        )
    if extra.get("min_step", 0.0) > extra.get("max_step", math.inf):
        raise ArgumentError(
            f"solver_kwargs['min_step'] = {extra['min_step']:g} exceeds "
            f"solver_kwargs['max_step'] = {extra['max_step']:g}; give min_step <= "
            "max_step"
        )
    bound = (
        math.inf
        if divergence_bound is None
        else check_real(divergence_bound, "divergence_bound", low=0.0, low_open=True)
    )
    max_steps = check_int(max_steps, "max_steps", low=1)
    return SolverOptions(method, rtol, atol, extra, bound, max_steps)


def check_timepts(timepts) -> np.ndarray:
    """Sample times as a float array: 1-D, finite, >= 2 strictly increasing.

    Parameters
    ----------
    timepts : array_like
        The sample times.

    Returns
    -------
    numpy.ndarray
        The times as a 1-D float64 array, unchanged in value.

    Raises
    ------
    ArgumentTypeError
        If ``timepts`` is not an array of real numbers (booleans included).
    ArgumentError
        If it is not 1-D, has fewer than 2 entries, a NaN/inf entry, is not
        strictly increasing, or has an interval shorter than
        :data:`MIN_INTERVAL` or than 4 round-offs of its times (ODEPACK's
        LSODA cannot step it: it returns NaN or stops at the start).

    Examples
    --------
    >>> check_timepts([0, 1, 2])
    array([0., 1., 2.])
    >>> check_timepts([0, 2, 1])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: timepts must be strictly increasing; ...
    """
    if timepts is None or isinstance(timepts, str | bytes):
        raise ArgumentTypeError(
            "timepts must be an array of increasing times, e.g. "
            f"np.linspace(0, 10, 1001), got {type(timepts).__name__}"
        )
    T = check_real_array(timepts, "timepts", ndim=1)
    if T.size < 2:
        raise ArgumentError(
            f"timepts must hold at least 2 times, got {T.size}; pass e.g. "
            "np.linspace(0, 10, 1001)"
        )
    steps = np.diff(T)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise ArgumentError(
            "timepts must be strictly increasing; "
            f"timepts[{k + 1}] = {T[k + 1]:g} follows timepts[{k}] = {T[k]:g}"
        )
    floor = np.maximum(
        MIN_INTERVAL, 4.0 * _EPS * np.maximum(np.abs(T[:-1]), np.abs(T[1:]))
    )
    if np.any(steps < floor):
        k = int(np.argmax(steps < floor))
        raise ArgumentError(
            f"timepts[{k + 1}] - timepts[{k}] = {steps[k]:g} is shorter than "
            f"the solvers can step ({floor[k]:g}: at least {MIN_INTERVAL:g} and "
            "4 round-offs of the time); sample at longer intervals, or rescale "
            "time in the model"
        )
    return T
