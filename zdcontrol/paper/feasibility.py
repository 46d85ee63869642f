"""Where a paper's desired path is out of the output's reach.

:func:`output_lower_bound` (``y2 = x1^2 + x3^2`` cannot go below 0),
:func:`path_function` (a path as a vectorised function of time),
:func:`infeasible_intervals` (where a desired path goes below the bound) and
:func:`feasibility` (the three for a scenario): the numbers behind the
verdicts of Figures 6-8 in :mod:`~zdcontrol.paper.analysis`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..blocks.reference import parse_path
from ..exceptions import ReferenceSignalError
from ..model.affine import AffineSystem
from ..symbolic.iosys import TIME
from ..symbolic.names import lambdify
from .scenarios import FigureScenario

__all__ = ["feasibility", "infeasible_intervals", "output_lower_bound", "path_function"]


def output_lower_bound(system: AffineSystem) -> float | None:
    """A lower bound of the output ``h(x)`` over the whole state space.

    Parameters
    ----------
    system : AffineSystem
        The model.

    Returns
    -------
    float or None
        0.0 when sympy proves ``h >= 0`` (with Table 1 values), else None
        (no bound known, every real path is reachable as far as the sign is
        concerned).

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> output_lower_bound(flexible_joint(output="nonlinear"))
    0.0
    >>> output_lower_bound(flexible_joint()) is None
    True
    """
    h = system.numeric(system.h)
    return 0.0 if h.is_nonnegative else None


def path_function(path):
    """A desired path as a numpy function of ``t`` and its sympy expression.

    Parameters
    ----------
    path : str or sympy.Expr
        The path in ``t``.

    Returns
    -------
    function, sympy.Expr

    Raises
    ------
    ReferenceSignalError
        If the path depends on anything but ``t``.

    Examples
    --------
    >>> fun, expr = path_function("sin(t)")
    >>> float(fun(0.0))
    0.0
    """
    expr = parse_path(path)
    return lambdify(TIME, expr, "numpy"), expr


def infeasible_intervals(
    path, horizon: float, level: float = 0.0, samples: int = 4001
) -> list[tuple[float, float]]:
    """The sub-intervals of ``[0, horizon]`` where a path is below ``level``.

    Sign changes of ``path - level`` are bracketed on a uniform grid of
    ``samples`` points and each crossing is refined with Brent's method to
    machine precision; a touching zero without a sign change bounds no
    interval. An interval cut by the ends of the horizon starts or ends there.

    Parameters
    ----------
    path : str or sympy.Expr
        The desired path in ``t``.
    horizon : float
        Final time, > 0.
    level : float, default 0.0
        The lower bound of the output (see :func:`output_lower_bound`).
    samples : int, default 4001
        Grid size of the bracketing; it must resolve the shortest interval.

    Returns
    -------
    list of (float, float)
        Open intervals ``(start, end)`` in increasing order.

    Raises
    ------
    ValueError
        If ``horizon`` is not finite and > 0.
    ReferenceSignalError
        If the path is not a finite function of ``t`` on the grid.

    Examples
    --------
    >>> [(round(a, 6), round(b, 6)) for a, b in infeasible_intervals("sin(t)", 10.0)]
    [(3.141593, 6.283185), (9.424778, 10.0)]
    """
    if not (math.isfinite(horizon) and horizon > 0):
        raise ValueError(f"horizon must be finite and > 0, got {horizon}")
    fun, _ = path_function(path)

    def g(t):
        return float(fun(t)) - level

    grid = np.linspace(0.0, horizon, samples)
    with np.errstate(all="ignore"):
        values = np.array([g(t) for t in grid])
    if not np.all(np.isfinite(values)):
        raise ReferenceSignalError(f"the path {path} is not finite on [0, {horizon}]")
    sign = np.sign(values)
    # Zeros on grid points take the sign of the next non-zero sample.
    for i in range(sign.size - 2, -1, -1):
        if sign[i] == 0:
            sign[i] = sign[i + 1]
    crossings = []
    for j in np.flatnonzero(sign[:-1] != sign[1:]):
        i = int(j)
        a, b = grid[i], grid[i + 1]
        root = a if values[i] == 0 else brentq(g, a, b, xtol=1e-14, rtol=1e-15)
        crossings.append((float(root), int(sign[i + 1])))
    intervals, start = [], 0.0 if sign[0] < 0 else None
    for root, new_sign in crossings:
        if new_sign < 0:
            start = root
        elif start is not None:
            intervals.append((start, root))
            start = None
    if start is not None:
        intervals.append((start, float(horizon)))
    # A zero at the very end of the horizon bounds no interval of positive length.
    return [(a, b) for a, b in intervals if b - a > 1e-9 * horizon]


def feasibility(scenario: FigureScenario) -> dict:
    """Where the scenario's path is out of the output's range.

    Parameters
    ----------
    scenario : FigureScenario
        The scenario (plant output, path, horizon).

    Returns
    -------
    dict
        ``output_lower_bound`` (see :func:`output_lower_bound`),
        ``infeasible_intervals`` (list of ``[start, end]``) and
        ``infeasible_fraction`` of the horizon.

    Examples
    --------
    >>> from zdcontrol.paper import SCENARIOS
    >>> f = feasibility(SCENARIOS["figure7"])
    >>> f["output_lower_bound"], f["infeasible_intervals"][0]
    (0.0, [2.5, 7.5])
    """
    level = output_lower_bound(scenario.plant())
    intervals = (
        []
        if level is None
        else infeasible_intervals(scenario.path, scenario.horizon, level)
    )
    return {
        "output_lower_bound": level,
        "infeasible_intervals": [list(iv) for iv in intervals],
        "infeasible_fraction": sum(b - a for a, b in intervals) / scenario.horizon,
    }
