"""Bounded normalisation: exact values, cancelled fractions, determinants.

Every symbolic step that can blow up (expanding, cancelling, factoring,
determinants) is measured before it is taken: the number of operations
(:func:`sympy.count_ops`), an estimate of the number of terms an expansion
makes (:func:`expansion_size`), polynomial degrees. A step over its budget is
not taken and the caller falls back to numbers (and says so). The budgets
are sized so that each step takes well under a second on expressions that
pass them.
"""

from __future__ import annotations

import sympy as sp
from sympy.matrices.utilities import dotprodsimp

__all__ = [
    "DERIVATIVE_NODES",
    "EXPAND_TERMS",
    "NORMAL_OPS",
    "at_values",
    "bounded_determinant",
    "derivative_size",
    "expansion_size",
    "rational_form",
]

#: Expressions with more operations than this are not cancelled.
NORMAL_OPS = 3000
#: Expansions estimated to make more terms than this are not done.
EXPAND_TERMS = 4000
#: Numerators and denominators of higher total degree are not cancelled.
MAX_DEGREE = 40
#: Determinants of larger matrices are not taken symbolically.
MAX_DET_SIZE = 6
#: Derivatives estimated to have more tree nodes than this are not taken.
DERIVATIVE_NODES = 6000


def at_values(expr: sp.Expr, values: dict) -> sp.Expr:
    """``expr`` with parameter values and floats made exact decimals.

    Parameters
    ----------
    expr : sympy.Expr
    values : dict of sympy.Symbol to float

    Returns
    -------
    sympy.Expr
        With each value and each float written as the rational of its
        shortest decimal form (``0.0021`` is ``21/10000``).

    Examples
    --------
    >>> import sympy as sp
    >>> x, k = sp.symbols("x k")
    >>> at_values(0.5 * x + k, {k: 0.25})
    x/2 + 1/4
    """

    def exact(value) -> sp.Rational:
        return sp.Rational(repr(float(value)))

    expr = sp.sympify(expr).xreplace({p: exact(v) for p, v in values.items()})
    return expr.xreplace({f: exact(f) for f in expr.atoms(sp.Float)})


def expansion_size(expr: sp.Expr, cap: int = EXPAND_TERMS) -> int:
    """An upper estimate of the number of terms ``sympy.expand`` makes.

    Sums add their terms' counts, products multiply them, positive integer
    powers raise them (multinomial bound); the estimate stops counting at
    ``cap + 1``.

    Parameters
    ----------
    expr : sympy.Expr
    cap : int, default EXPAND_TERMS

    Returns
    -------
    int

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> expansion_size((x + y + 1)**2 * (x - y))
    12
    """
    limit = cap + 1

    def size(e) -> int:
        if e.is_Add:
            return min(limit, sum(size(a) for a in e.args))
        if e.is_Mul:
            total = 1
            for a in e.args:
                total = min(limit, total * size(a))
            return total
        if e.is_Pow and e.exp.is_Integer:
            base = size(e.base)
            n = abs(int(e.exp))
            if base == 1:
                return 1
            count = 1
            for i in range(1, min(n, 64) + 1):  # C(base + n - 1, n)
                count = count * (base + i - 1) // i
                if count > limit:
                    return limit
            return count
        return 1

    return size(sp.sympify(expr))


def derivative_size(
    expr: sp.Expr, symbol: sp.Symbol, cap: int = DERIVATIVE_NODES
) -> int:
    """An estimate of the number of tree nodes of ``diff(expr, symbol)``.

    The product rule makes one term per factor that depends on ``symbol``,
    each a copy of the other factors; the chain rule copies a function or a
    power and its argument. The estimate adds these sizes before sympy
    collects like terms (so it is generous, typically 2 to 4 times the size
    of the derivative sympy returns) and stops counting at ``cap + 1``: it
    costs one walk of the expression.

    Parameters
    ----------
    expr : sympy.Expr
    symbol : sympy.Symbol
        The variable of differentiation.
    cap : int, default DERIVATIVE_NODES

    Returns
    -------
    int

    Examples
    --------
    >>> import sympy as sp
    >>> t = sp.Symbol("t")
    >>> derivative_size(sp.sin(t) * sp.cos(2 * t), t)
    33
    >>> product = sp.Mul(*[sp.sin(k * t) for k in range(1, 61)])
    >>> derivative_size(product, t) > DERIVATIVE_NODES
    True
    """
    limit = cap + 1
    sizes: dict = {}

    def size(e) -> int:
        if e not in sizes:
            sizes[e] = min(limit, 1 + sum(size(a) for a in e.args))
        return sizes[e]

    def dsize(e) -> int:
        if not e.has(symbol):
            return 0
        if not e.args:
            return 1
        if e.is_Add:
            total = 1 + sum(dsize(a) for a in e.args)
        elif e.is_Mul:
            whole = sum(size(a) for a in e.args)
            total = 1 + sum(
                2 + dsize(a) + whole - size(a) for a in e.args if a.has(symbol)
            )
        else:  # a function or a power: its own size again, times the inner derivatives
            total = 2 + 2 * size(e) + sum(dsize(a) for a in e.args)
        return min(limit, total)

    return dsize(sp.sympify(expr))


def _degree(poly_expr: sp.Expr) -> int:
    try:
        return int(sp.Poly(poly_expr).total_degree())
    except (sp.PolynomialError, sp.GeneratorsNeeded, ValueError):
        return 0


def rational_form(expr: sp.Expr) -> tuple[sp.Expr, sp.Expr] | None:
    """``(numerator, denominator)`` with common factors cancelled, or None.

    None when the expression is over budget (:data:`NORMAL_OPS` operations,
    :data:`EXPAND_TERMS` expanded terms, :data:`MAX_DEGREE`). Functions
    (``cos(q2)``...) are kept as generators.

    Parameters
    ----------
    expr : sympy.Expr
        Exact (see :func:`at_values`), so that cancellation is exact.

    Returns
    -------
    tuple of sympy.Expr or None

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> rational_form(1 / (1 / (x + 1) + 1 / (x - 1)))
    (x**2 - 1, 2*x)
    """
    expr = sp.sympify(expr)
    if sp.count_ops(expr) > NORMAL_OPS:
        return None
    together = sp.together(expr)
    numer, denom = sp.fraction(together)
    if expansion_size(numer) > EXPAND_TERMS or expansion_size(denom) > EXPAND_TERMS:
        return None
    numer, denom = sp.expand(numer), sp.expand(denom)
    if max(_degree(numer), _degree(denom)) > MAX_DEGREE:
        return None
    try:
        numer, denom = sp.fraction(sp.cancel(numer / denom))
    except (sp.PolynomialError, NotImplementedError):
        return None
    return numer, denom


def bounded_determinant(M: sp.Matrix, *, limit: bool = True) -> sp.Expr | None:
    """The determinant, division-free and unsimplified, or None if too big.

    Products for ``2 x 2``; the Berkowitz algorithm (no divisions, no zero
    tests on pivots, no intermediate simplification) beyond, on matrices up
    to :data:`MAX_DET_SIZE` whose entries have at most :data:`NORMAL_OPS`
    operations in all (``limit=False`` lifts these bounds; the algorithm
    takes ``O(n^4)`` products). The result is not expanded.

    Parameters
    ----------
    M : sympy.Matrix
        Square.
    limit : bool, default True
        Whether to refuse large matrices.

    Returns
    -------
    sympy.Expr or None

    Examples
    --------
    >>> import sympy as sp
    >>> a, b = sp.symbols("a b")
    >>> bounded_determinant(sp.Matrix([[a, b], [b, a]]))
    a**2 - b**2
    """
    n = M.rows
    if n == 1:
        return M[0, 0]
    if n == 2:
        return M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    if limit and (n > MAX_DET_SIZE or sum(sp.count_ops(e) for e in M) > NORMAL_OPS):
        return None
    with dotprodsimp(False):
        return M.det(method="berkowitz")
