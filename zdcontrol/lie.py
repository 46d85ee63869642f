"""Lie derivatives, relative degree and the ZD coefficients of eq. (5).

Everything here is exact sympy: the formulas of the paper are *derived* from
the model, never transcribed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import combinations

import sympy as sp

from .exceptions import DesignError

__all__ = ["RelativeDegree", "lie_derivative", "zd_coefficients"]


def lie_derivative(
    expr: sp.Expr, field: Sequence[sp.Expr], states: Sequence[sp.Symbol], k: int = 1
) -> sp.Expr:
    """Return the ``k``-th Lie derivative of a scalar along a vector field.

    Implements eq. (6) of the paper, ``L_f^k h = (dL_f^{k-1}h/dx)^T f`` with
    ``L_f^0 h = h``.

    Parameters
    ----------
    expr : sympy.Expr
        The scalar function ``h(x)``.
    field : sequence of sympy.Expr
        The vector field ``f(x)``, one entry per state.
    states : sequence of sympy.Symbol
        The state symbols ``x``.
    k : int, default 1
        The order, ``k >= 0``.

    Returns
    -------
    sympy.Expr
        ``L_f^k h``, expanded.

    Raises
    ------
    ValueError
        If ``k < 0``.

    Examples
    --------
    >>> import sympy as sp
    >>> x1, x2 = sp.symbols("x1 x2")
    >>> lie_derivative(x1**2, [x2, -x1], [x1, x2])
    2*x1*x2
    """
    if k < 0:
        raise ValueError(f"the order of a Lie derivative must be >= 0, got {k}")
    result = sp.sympify(expr)
    for _ in range(k):
        result = sp.expand(
            sum(sp.diff(result, s) * fi for s, fi in zip(states, field, strict=True))
        )
    return result


@dataclass(frozen=True)
class RelativeDegree:
    """The relative degree of a single-output system and its decoupling term.

    Returned by :meth:`AffineSystem.relative_degree`; ``int()`` of it is the
    degree. Each parameter is kept as the attribute of the same name.

    Parameters
    ----------
    degree : int
        The relative degree ``r``: the first ``r`` with ``L_G L_f^{r-1} h`` not
        identically zero.
    decoupling : sympy.Expr
        ``L_G L_f^{r-1} h`` (symbolic parameters kept).
    case : int
        1 when the decoupling term is a non-zero constant or of one sign on
        the whole state space (the ZD law is defined everywhere), 2 when it
        vanishes somewhere (the divided-by-zero, DBZ, problem).
    dbz_set : list of sympy.Eq or None
        For Case II, the set where the decoupling term vanishes, as equations
        in the states (for example ``[Eq(x1, x3)]``); ``None`` in Case I.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> rd = flexible_joint().relative_degree()
    >>> rd.degree, rd.case, rd.dbz_set
    (4, 1, None)
    >>> rd.decoupling
    K_g*K_m*K_s/(J_h*J_l*R_m)
    >>> rd2 = flexible_joint(output="nonlinear").relative_degree()
    >>> int(rd2), rd2.case, rd2.dbz_set
    (2, 2, [Eq(x1, x3)])
    """

    degree: int
    decoupling: sp.Expr
    case: int
    dbz_set: list | None

    def __int__(self) -> int:
        return self.degree


def classify_decoupling(
    expr: sp.Expr, states: Sequence[sp.Symbol], values: dict
) -> tuple[int, list | None]:
    """Decide whether a decoupling term can vanish (Case II) or not (Case I).

    Parameters
    ----------
    expr : sympy.Expr
        The decoupling term ``L_G L_f^{r-1} h``.
    states : sequence of sympy.Symbol
        The state symbols.
    values : dict
        Numeric parameter values substituted before the sign analysis.

    Returns
    -------
    case : int
        1 or 2, as in :class:`RelativeDegree`.
    dbz_set : list of sympy.Eq or None
        The zero set for Case II.
    """
    real = {s: sp.Symbol(s.name, real=True) for s in states}
    back = {v: k for k, v in real.items()}
    num = sp.simplify(sp.sympify(expr).subs(values).xreplace(real))
    if num.is_positive or num.is_negative or not num.free_symbols & set(back):
        return 1, None
    for s in states:
        if not num.has(real[s]):
            continue
        try:
            roots = sp.solve(num, real[s])
        except NotImplementedError:
            break
        roots = [q for q in roots if q.is_real is not False]
        if roots:
            return 2, [sp.Eq(s, q.xreplace(back)) for q in roots]
    # No closed-form zero set and no proof of one sign: report the equation.
    return 2, [sp.Eq(sp.sympify(expr).subs(values), 0)]


def zd_coefficients(lambdas: Sequence[float], degree: int | None = None) -> tuple:
    """Coefficients ``c_1..c_n`` of the ZD error equation (5).

    ``c_k`` is the ``k``-th elementary symmetric polynomial of the
    ``lambda_i``, so that ``z^n + c_1 z^{n-1} + ... + c_n = prod(z + lambda_i)``
    and the characteristic roots of the error dynamics are ``-lambda_i``.

    Parameters
    ----------
    lambdas : sequence of float
        The ZD design parameters, all finite and positive (repeated values
        allowed).
    degree : int, optional
        The relative degree the design is for; when given, the number of
        lambdas must equal it.

    Returns
    -------
    tuple of float
        ``(c_1, ..., c_n)``.

    Raises
    ------
    DesignError
        If the count does not match ``degree`` or a value is not finite and
        positive.

    Examples
    --------
    >>> zd_coefficients([1, 2])
    (3.0, 2.0)
    """
    lams = validate_lambdas(lambdas, degree)
    return tuple(
        float(sum(math.prod(c) for c in combinations(lams, k)))
        for k in range(1, len(lams) + 1)
    )


def validate_lambdas(lambdas, degree: int | None = None) -> tuple:
    """Check ZD design parameters and return them as a tuple of floats.

    Parameters
    ----------
    lambdas : float or sequence of float
        One value per ZD order. A single number is accepted only when
        ``degree`` is given, and is then repeated ``degree`` times.
    degree : int, optional
        The relative degree.

    Returns
    -------
    tuple of float

    Raises
    ------
    DesignError
        On a wrong count or a value that is not finite and positive.
    """
    if isinstance(lambdas, int | float) and not isinstance(lambdas, bool):
        if degree is None:
            raise DesignError("give one lambda per order, as a sequence")
        lambdas = [lambdas] * degree
    lams = tuple(float(v) for v in lambdas)
    if not lams:
        raise DesignError("at least one lambda is required")
    if degree is not None and len(lams) != degree:
        raise DesignError(
            f"got {len(lams)} lambda(s) but the relative degree is {degree}: "
            f"a ZD controller of order {degree} needs exactly {degree} lambdas "
            "(or one number, repeated)"
        )
    bad = [v for v in lams if not (math.isfinite(v) and v > 0)]
    if bad:
        raise DesignError(
            f"every lambda must be finite and > 0 (they are minus the closed-loop "
            f"error poles); got {bad}"
        )
    return lams
