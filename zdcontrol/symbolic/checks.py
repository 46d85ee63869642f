"""Checks of sympy expressions: what zdcontrol's printers and backends can use.

:func:`check_expression` refuses what is not a real, finite scalar expression
made of constructs the code printers (``lambdify``, the compiled backends,
C99) can evaluate, and constants outside the range of double-precision
numbers (``1e308*10``, ``10**400``, ``exp(800)``, ``1e-600``), which every
backend would turn into ``inf`` or ``0``. The whitelist parser
(:func:`~zdcontrol.symbolic.parsing.parse_expression`) applies it to every
string it reads.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import sympy as sp

from ..exceptions import ExpressionError

__all__ = ["check_expression"]


# Classes the code printers cannot evaluate, or that are not real functions of
# real arguments, with the reason given to the user.
_UNSUPPORTED: tuple[tuple[type, str], ...] = (
    (sp.Integral, "an unevaluated integral"),
    (sp.Derivative, "an unevaluated derivative"),
    (sp.Subs, "an unevaluated substitution"),
    (sp.Sum, "an unevaluated sum"),
    (sp.Product, "an unevaluated product"),
    (sp.Limit, "an unevaluated limit"),
    (sp.Order, "an order term O(...)"),
    (sp.Lambda, "a Lambda"),
    (sp.core.function.AppliedUndef, "an undefined function"),
    (sp.MatrixExpr, "a matrix expression"),
    (sp.Indexed, "an indexed object"),
    (sp.IndexedBase, "an indexed object"),
    (sp.DiracDelta, "a DiracDelta, which cannot be evaluated numerically"),
    (sp.gamma, "a gamma function, which the compiled backends cannot print"),
    (sp.loggamma, "a loggamma function, which the compiled backends cannot print"),
    (sp.zeta, "a zeta function, which the compiled backends cannot print"),
    (sp.re, "re(), which has no place in a real model"),
    (sp.im, "im(), which has no place in a real model"),
    (sp.arg, "arg(), which has no place in a real model"),
    (sp.conjugate, "conjugate(), which has no place in a real model"),
    (sp.Set, "a set"),
    (sp.Tuple, "a tuple"),
)


def _nodes(expr: sp.Basic):
    """Every sub-expression, skipping the conditions of a Piecewise."""
    stack = [expr]
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, sp.Piecewise):
            stack.extend(pair.expr for pair in node.args)
        elif isinstance(node, sp.Basic):
            stack.extend(node.args)


def _problem(expr: sp.Expr) -> str | None:
    for node in _nodes(expr):
        if node.is_Symbol or not isinstance(node, sp.Basic):
            continue
        for cls, reason in _UNSUPPORTED:
            if isinstance(node, cls):
                return f"{reason}: {str(node)[:100]}"
        if isinstance(node, sp.logic.boolalg.Boolean | sp.Rel):
            return f"the relation or boolean {str(node)[:100]}"
        if isinstance(node, sp.factorial) and not node.is_number:
            return f"a factorial of a non-constant: {node}"
        if node in (sp.oo, -sp.oo, sp.zoo) or (node.is_Number and node.is_infinite):
            return f"an infinite value ({node})"
        if node is sp.nan:
            return "NaN"
        if node is sp.I or (node.is_Number and node.is_real is False):
            return "the imaginary unit I (zdcontrol models and references are real)"
        if isinstance(node, sp.Function) and node.is_number:
            value = node.evalf(15)
            if value.has(sp.I) or value.is_real is False:
                return f"the complex value {node} = {value}"
    return None


#: The range of double-precision numbers, in which every backend computes.
_DOUBLE_MAX = sys.float_info.max
_DOUBLE_TINY = 5e-324


def _beyond_double(node: sp.Expr) -> bool:
    """Whether a numeric node has no finite double-precision value (or, for a
    number, one that is not zero but rounds to zero)."""
    if node.is_Number:
        try:
            value = float(node)
        except OverflowError:
            return True
        return not math.isfinite(value) or (value == 0.0 and node.is_zero is False)
    value = node.evalf(15)
    if not value.is_Number:
        return False  # complex or undefined: reported as such
    try:
        return not math.isfinite(float(value))
    except (OverflowError, TypeError):
        return True


def _shown(node: sp.Expr) -> str:
    value = str(sp.N(node, 3)).replace("E", "e")
    return value if node.is_Number else f"{str(node)[:60]} = {value}"


def _range_problem(expr: sp.Expr) -> str | None:
    """The first constant (innermost first) beyond double precision, or None.

    A constant is a numeric node, or the numeric factors (terms) of a product
    (sum) with symbols: ``1e308*pi*x`` is evaluated as ``(1e308*pi)*x``.
    """
    numeric: dict[sp.Basic, bool] = {}
    stack: list[tuple[sp.Basic, bool]] = [(expr, False)]
    while stack:
        node, done = stack.pop()
        if node in numeric:
            continue
        children = (
            [pair.expr for pair in node.args]
            if isinstance(node, sp.Piecewise)
            else list(node.args)
        )
        if not done and children:
            stack.append((node, True))
            stack.extend((c, False) for c in children if c not in numeric)
            continue
        numeric[node] = isinstance(node, sp.Expr) and (
            bool(node.is_number)
            if node.is_Atom
            else all(numeric.get(c, False) for c in children)
        )
        candidate = node if numeric[node] else None
        if candidate is None and isinstance(node, sp.Mul | sp.Add):
            part = [c for c in children if numeric.get(c, False)]
            candidate = node.func(*part) if len(part) > 1 else None
        if candidate is not None and _beyond_double(candidate):
            return _shown(candidate)
    return None


def check_expression(expr, what: str = "the expression") -> sp.Expr:
    """Check that a sympy expression is one zdcontrol can use.

    Parameters
    ----------
    expr : sympy.Expr, int or float
        The expression (Python and numpy real numbers are converted).
    what : str, default "the expression"
        What it is, for the messages.

    Returns
    -------
    sympy.Expr
        ``expr`` as a sympy expression (a number becomes ``sympy.Float`` or
        ``sympy.Integer``).

    Raises
    ------
    ExpressionError
        If ``expr`` is not a sympy scalar expression (a string, a matrix, a
        relational or boolean, a set...), has a complex, infinite or NaN value,
        or contains a construct the code printers cannot handle (unevaluated
        ``Integral``/``Derivative``/``Sum``, ``Lambda``, undefined functions,
        matrix symbols, ``gamma``, ``DiracDelta``, ``re``/``im``...), or a
        constant outside the range of double precision (``10**400``,
        ``exp(800)``, ``1e-600``, the product ``1e308*pi``); the message
        names the term or the constant.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> check_expression(sp.sin(x) + 1)
    sin(x) + 1
    >>> check_expression(sp.I * x)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ExpressionError: the expression I*x contains the ...
    """
    if isinstance(expr, bool | np.bool_):
        raise ExpressionError(f"{what} is a boolean ({expr}); give an expression")
    if isinstance(expr, np.generic):
        expr = expr.item()
    if isinstance(expr, complex):
        raise ExpressionError(f"{what} is complex ({expr}); models are real")
    if isinstance(expr, int | float):
        if not math.isfinite(expr):
            raise ExpressionError(f"{what} is not finite ({expr}); give a finite value")
        expr = sp.Integer(expr) if isinstance(expr, int) else sp.Float(expr)
    if isinstance(expr, str):
        raise ExpressionError(
            f"{what} is a string where a sympy expression was expected; parse it "
            "with parse_expression"
        )
    if isinstance(expr, sp.MatrixBase | np.ndarray | list | tuple):
        raise ExpressionError(
            f"{what} is a matrix or sequence ({type(expr).__name__}); give one "
            "scalar expression"
        )
    if isinstance(expr, sp.logic.boolalg.Boolean | sp.Rel) and not expr.is_Symbol:
        raise ExpressionError(
            f"{what} is a relation or boolean ({expr}); give an expression with a "
            "numeric value"
        )
    if not isinstance(expr, sp.Expr):
        raise ExpressionError(
            f"{what} must be a sympy expression or a string, got "
            f"{type(expr).__name__} {str(expr)[:100]!r}"
        )
    problem = _problem(expr)
    if problem:
        raise ExpressionError(
            f"{what} {str(expr)[:200]} contains {problem}; zdcontrol models and "
            "references use real elementary functions of real arguments"
        )
    constant = _range_problem(expr)
    if constant:
        raise ExpressionError(
            f"{what} contains the constant {constant}, outside the range of "
            f"double-precision numbers ({_DOUBLE_TINY:.0e} to {_DOUBLE_MAX:.3g} in "
            "magnitude) in which every backend computes; rescale the model (other "
            "units) so that its numbers stay in range"
        )
    return expr
