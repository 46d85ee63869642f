"""Can the output follow the path? Its range on the state space against the path's.

An output ``y = h(x)`` can only track values that ``h`` takes somewhere: the
paper's nonlinear output ``y2 = x1^2 + x3^2`` is never negative, so a path
such as ``0.5 sin(t)`` cannot be followed while it is below 0 (the paper's
Figures 7 and 8). :func:`output_bounds` gives bounds of ``h`` valid on the
whole real state space, by interval arithmetic on its terms (a constant, a
term sympy proves non-negative or non-positive, a multiple of a sine or a
cosine); :func:`check_path_range` compares them with the path's values and
warns when the path leaves them. Bounds that cannot be proved are infinite,
so the warning is never raised for a path the output might reach.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import sympy as sp

from ..exceptions import PathRangeWarning
from ..symbolic.iosys import TIME
from ..symbolic.names import lambdify

__all__ = ["check_path_range", "output_bounds"]

#: Where the path's values are looked at: ``t`` in [0, HORIZON] s, SAMPLES points.
HORIZON, SAMPLES = 100.0, 20001


def _term_bounds(term: sp.Expr) -> tuple[float, float]:
    if term.is_number:
        value = float(term)
        return value, value
    coeff, rest = term.as_coeff_Mul()
    c = float(coeff)
    if isinstance(rest, sp.sin | sp.cos) and rest.args[0].is_real:
        return -abs(c), abs(c)
    if rest.is_nonnegative:
        return (0.0, math.inf) if c >= 0 else (-math.inf, 0.0)
    if rest.is_nonpositive:
        return (-math.inf, 0.0) if c >= 0 else (0.0, math.inf)
    return -math.inf, math.inf


def output_bounds(expr: sp.Expr) -> tuple[float, float]:
    """Lower and upper bounds of an output on the whole real state space.

    Each term of the sum is bounded on its own (a constant; a term sympy
    proves non-negative or non-positive, such as a square or an
    exponential; ``c sin(.)`` and ``c cos(.)`` in ``[-|c|, |c|]``) and the
    bounds add; the sign of the whole expression, where sympy proves it,
    bounds it too. The result is a valid, not necessarily tight, enclosure
    of the output's range. A bound that cannot be shown is infinite.

    Parameters
    ----------
    expr : sympy.Expr
        ``h(x)`` with numeric parameter values, in real state symbols.

    Returns
    -------
    (float, float)
        ``lower <= h(x) <= upper`` for every real ``x``.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x3 = sp.symbols("x1 x3", real=True)
    >>> output_bounds(x1**2 + x3**2), output_bounds(1 + 2 * sp.sin(x1))
    ((0.0, inf), (-1.0, 3.0))
    >>> output_bounds(x1**2 + (x3 - 1) ** 2), output_bounds(x1 + x3)
    ((0.0, inf), (-inf, inf))
    """
    lower = upper = 0.0
    for term in sp.Add.make_args(expr):
        lo, hi = _term_bounds(term)
        lower, upper = lower + lo, upper + hi
    if expr.is_nonnegative:
        lower = max(lower, 0.0)
    if expr.is_nonpositive:
        upper = min(upper, 0.0)
    return lower, upper


def _path_samples(path: sp.Expr) -> tuple[np.ndarray, np.ndarray] | None:
    times = np.linspace(0.0, HORIZON, SAMPLES)
    try:
        with np.errstate(all="ignore"):
            values = np.broadcast_to(
                np.asarray(lambdify([TIME], path, "numpy")(times), dtype=float),
                times.shape,
            )
    except (ArithmeticError, TypeError, ValueError):
        return None
    keep = np.isfinite(values)
    return times[keep], values[keep]


def check_path_range(plant, reference) -> None:
    """Warn when a reference path leaves the range of the output it is for.

    Parameters
    ----------
    plant : Model
        A symbolic model (other plants are not checked).
    reference : control.InputOutputSystem
        A block made by :func:`~zdcontrol.reference` (its ``path`` is read;
        other blocks are not checked).

    Warns
    -----
    PathRangeWarning
        One per output whose path leaves its bounds, naming the output, the
        bounds, the path and the first time (within ``[0, 100]`` s) at which
        the path is beyond them.

    Examples
    --------
    >>> import warnings, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint(output="nonlinear")
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     check_path_range(plant, zd.reference("0.5*sin(t)", 2))
    >>> [w.category.__name__ for w in caught]
    ['PathRangeWarning']
    """
    paths = getattr(reference, "path", None)
    if paths is None or not getattr(plant, "symbolic", False):
        return
    paths = paths if isinstance(paths, tuple) else (paths,)
    outputs = list(getattr(plant, "outputs_h", ()))
    if len(paths) != len(outputs):
        return
    for name, h, path in zip(plant.output_names, outputs, paths, strict=True):
        lower, upper = output_bounds(plant.numeric(h))
        if math.isinf(lower) and math.isinf(upper):
            continue
        samples = _path_samples(path)
        if samples is None:
            continue
        times, values = samples
        outside = (values < lower) | (values > upper)
        if not outside.any():
            continue
        k = int(np.argmax(outside))
        side, bound = ("below", lower) if values[k] < lower else ("above", upper)
        warnings.warn(
            f"the path {path} for the output {name} = {h} of {plant.name} is "
            f"{side} {bound:.6g} at t = {times[k]:.4g} s (value {values[k]:.6g}), "
            f"but {name} is never {side} {bound:.6g} on the whole state space "
            f"(its range lies in [{lower:.6g}, {upper:.6g}]): no state gives that "
            "value, so the loop cannot track the path there (a ZD law drives the "
            "state away, ZGD stops following). Shift or scale the path into the "
            "output's range.",
            PathRangeWarning,
            stacklevel=3,
        )
