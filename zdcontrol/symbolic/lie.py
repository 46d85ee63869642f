"""Lie derivatives and the numeric zero test, on sympy expressions.

Whether an expression is identically zero is decided by a numeric zero
test at seeded random points (the idea of Wolfram's ``ZeroTest``),
evaluated in 30 and 60 digits, before (and instead of) any symbolic
simplification, so that the symbolic work stays bounded.
"""

from __future__ import annotations

import random
from collections.abc import Sequence

import mpmath
import sympy as sp

from ..base.validation import check_int
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
)
from .names import lambdify
from .parsing import MAX_ORDER, check_expression, to_expression
from .regularity import PIECEWISE

__all__ = ["is_zero", "lie_derivative", "lie_step"]

_SEED = 20231605


#: Expressions with more operations than this are not simplified for display.
_TIDY_OPS = 400


def lie_derivative(expr, field: Sequence, states: Sequence, k: int = 1) -> sp.Expr:
    """Return the ``k``-th Lie derivative of a scalar along a vector field.

    Implements eq. (6) of the paper, ``L_f^k h = (dL_f^{k-1}h/dx)^T f`` with
    ``L_f^0 h = h``.

    Parameters
    ----------
    expr : sympy.Expr or str
        The scalar function ``h(x)``.
    field : sequence of sympy.Expr or str
        The vector field ``f(x)``, one entry per state.
    states : sequence of sympy.Symbol or str
        The state symbols ``x`` (strings become real symbols).
    k : int, default 1
        The order, ``k >= 0``.

    Returns
    -------
    sympy.Expr
        ``L_f^k h``, expanded.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        If ``k`` is not an integer ``>= 0`` or the field and the states have
        different lengths.
    ExpressionError
        For a string outside the whitelist of
        :func:`~zdcontrol.symbolic.parsing.parse_expression`. Strings may use the
        states and the symbols of the sympy entries.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> lie_derivative(x1**2, [x2, -x1], [x1, x2])
    2*x1*x2
    >>> lie_derivative("x1**2", ["x2", "-x1"], ["x1", "x2"], k=2)
    -2*x1**2 + 2*x2**2
    """
    k = check_order(k)
    if isinstance(states, str) or not isinstance(states, Sequence):
        raise ArgumentTypeError(
            f"states must be a list of symbols or names, got {type(states).__name__}"
        )
    if isinstance(field, str) or not isinstance(field, Sequence | sp.MatrixBase):
        raise ArgumentTypeError(
            f"field must be a list of expressions, got {type(field).__name__}"
        )
    syms = []
    for s in states:
        if isinstance(s, str) and s.isidentifier():
            syms.append(sp.Symbol(s, real=True))
        elif isinstance(s, sp.Symbol):
            syms.append(s)
        else:
            raise ArgumentTypeError(f"a state must be a Symbol or a name, got {s!r}")
    field = list(field)
    if len(field) != len(syms):
        raise ArgumentError(
            f"the field has {len(field)} entries but there are {len(syms)} states"
        )
    names = {s.name: s for s in syms}
    for item in [expr, *field]:
        if isinstance(item, sp.Basic):
            names.update({s.name: s for s in item.free_symbols if s.name not in names})
    result = to_expression(expr, names, "the expression")
    vector = [to_expression(fi, names, f"field[{i}]") for i, fi in enumerate(field)]
    for _ in range(k):
        result = sp.expand(
            sum(sp.diff(result, s) * fi for s, fi in zip(syms, vector, strict=True))
        )
    return result


def lie_step(expr: sp.Expr, field: Sequence, states: Sequence) -> sp.Expr:
    """One Lie derivative ``dexpr/dx . field``, expanded when polynomial.

    Polynomial results are expanded (their size stays the number of
    monomials); rational and transcendental ones are kept as sums of
    products, since expanding a field like ``M(q)^-1`` blows up.

    Parameters
    ----------
    expr : sympy.Expr
    field : sequence of sympy.Expr
        One entry per state.
    states : sequence of sympy.Symbol

    Returns
    -------
    sympy.Expr
        The derivative of ``expr`` along ``field``.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> lie_step((x1 + x2)**2, [x2, -x1], [x1, x2])
    -2*x1**2 + 2*x2**2
    """
    result = sp.Add(
        *(
            sp.diff(expr, x) * fx
            for x, fx in zip(states, field, strict=True)
            if fx != 0 and expr.has(x)
        )
    )
    return sp.expand(result) if result.is_polynomial(*states) else result


def check_order(k) -> int:
    """Check a derivative order: an integer in ``0 .. MAX_ORDER``.

    Parameters
    ----------
    k : int
        Python or numpy integer.

    Returns
    -------
    int
        ``k`` as a Python int.

    Raises
    ------
    ArgumentTypeError
        If ``k`` is not an integer (``bool`` included).
    ArgumentError
        If it is negative or above :data:`~zdcontrol.symbolic.parsing.MAX_ORDER`.

    Examples
    --------
    >>> import numpy as np
    >>> check_order(np.int64(3))
    3
    """
    k = check_int(k, "k", low=0)
    if k > MAX_ORDER:
        raise ArgumentError(f"k must be <= {MAX_ORDER}, got {k}")
    return k


def _point_value(symbol: sp.Symbol, rng: random.Random) -> mpmath.mpf:
    magnitude = rng.uniform(0.3, 2.7)
    if symbol.is_positive or symbol.is_nonnegative:
        return mpmath.mpf(magnitude)
    if symbol.is_negative or symbol.is_nonpositive:
        return mpmath.mpf(-magnitude)
    return mpmath.mpf(magnitude if rng.random() < 0.5 else -magnitude)


def is_zero(expr, values: dict | None = None, points: int = 4) -> bool | None:
    """Numeric zero test: is ``expr`` identically zero?

    The expression is evaluated, with ``values`` substituted, at ``points``
    seeded random points of its other free symbols (signs respecting their
    assumptions), in 30 and in 60 significant digits. A non-zero value shows
    up equal in both precisions; an identically zero expression gives
    rounding noise that shrinks with the precision. The answer is exact with
    probability one for analytic expressions (the idea of Wolfram's
    ``ZeroTest``); expressions with ``Abs``, ``sign``, ``Max``... are tried at
    64 points at least. No symbolic simplification is done.

    Parameters
    ----------
    expr : sympy.Expr
        The expression.
    values : dict of sympy.Symbol to float, optional
        Symbols held at fixed values (the model's parameters).
    points : int, default 4
        Valid points to evaluate at.

    Raises
    ------
    ExpressionError
        If ``expr`` is not a sympy expression zdcontrol accepts (strings are
        refused: parse them first).

    Returns
    -------
    bool or None
        ``True`` if zero at every point, ``False`` if non-zero somewhere,
        ``None`` if no point of the domain could be evaluated.

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k", real=True)
    >>> is_zero(sp.sin(x)**2 + sp.cos(x)**2 - 1)
    True
    >>> is_zero((k - 2) * x, {k: 2.0}), is_zero((k - 2) * x)
    (True, False)
    """
    expr = check_expression(expr)
    if expr.is_zero is True or expr == 0:
        return True
    fixed = {s: mpmath.mpf(repr(float(v))) for s, v in (values or {}).items()}
    free = sorted(expr.free_symbols, key=lambda s: s.name)
    evaluate = _evaluator(expr, free)
    if evaluate is None:
        return None
    if expr.has(*PIECEWISE):
        points = max(points, 64)  # may vanish on an open set: look harder
    rng = random.Random(_SEED)
    valid = 0
    for _ in range(8 * points):
        point = [fixed[s] if s in fixed else _point_value(s, rng) for s in free]
        try:
            low, high = evaluate(point, 30), evaluate(point, 60)
        except (ArithmeticError, ValueError, TypeError, OverflowError):
            continue
        if low is None or high is None:
            continue
        valid += 1
        if high != 0 and abs(low - high) <= 1e-12 * abs(high):
            return False
        if valid >= points:
            break
    return True if valid else None


#: Expressions with more operations are evaluated by substitution, which costs
#: less than printing and compiling them.
_COMPILE_OPS = 2000


def _evaluator(expr: sp.Expr, free: list):
    """``evaluate(point, digits)``: the real value of ``expr`` at a point, in
    that many digits, or None where it is not finite and real."""
    if sp.count_ops(expr) > _COMPILE_OPS:

        def substituted(point, digits):
            values = {s: sp.Float(p, digits) for s, p in zip(free, point, strict=True)}
            value = expr.xreplace(values).evalf(digits)
            if not value.is_number or value.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
                return None
            real, imag = value.as_real_imag()
            if abs(imag) > 1e-40 * (1 + abs(real)):
                return None
            with mpmath.workdps(digits):
                return mpmath.mpf(sp.Float(real, digits)._mpf_)

        return substituted
    try:
        function = lambdify(free, expr, "mpmath")
    except Exception:
        return None

    def compiled(point, digits):
        with mpmath.workdps(digits):
            value = mpmath.mpmathify(function(*[mpmath.mpf(p) for p in point]))
            if isinstance(value, mpmath.mpc):
                if abs(value.imag) > 1e-40 * (1 + abs(value)):
                    return None
                value = value.real
            return value if mpmath.isfinite(value) else None

    return compiled


def tidy(expr: sp.Expr) -> sp.Expr:
    """A compact form of an expression, with bounded effort.

    Zero (by :func:`is_zero`) becomes ``0``; small expressions are factored
    (``sympy.factor``), larger ones are returned as they are (expanding or
    factoring them can take unbounded time).

    Parameters
    ----------
    expr : sympy.Expr
        Any expression.

    Returns
    -------
    sympy.Expr
        Equal to ``expr``, factored when that is cheap.

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k")
    >>> tidy(2*k*x - 2*k)
    2*k*(x - 1)
    """
    expr = check_expression(expr)
    if is_zero(expr):
        return sp.S.Zero
    if sp.count_ops(expr) > _TIDY_OPS:
        return expr
    try:
        return sp.factor(sp.cancel(expr))
    except (sp.PolynomialError, NotImplementedError):
        return expr
