"""The expressions of a symbolic model from what a user writes.

``h`` as one expression or a list, ``G`` as a vector or a matrix, ``dx/dt =
F(x, u)`` split into ``f + G u``, and the check that the expressions use
only the model's states and parameters. Strings go through the whitelist of
:func:`~zdcontrol.symbolic.parsing.to_expression`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import sympy as sp

from ..exceptions import ModelError
from ..symbolic.parsing import to_expression

__all__ = ["affine_split", "check_free_symbols", "parse_input_matrix", "parse_outputs"]


def parse_outputs(h, namespace) -> tuple:
    """The output expression(s): one expression, or a list of at least two.

    Parameters
    ----------
    h : sympy.Expr, str or sequence of them
    namespace : dict
        Names the strings may use.

    Returns
    -------
    tuple of sympy.Expr

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> parse_outputs(["x", "x**2"], {"x": x})
    (x, x**2)
    """
    if not isinstance(h, list | tuple):
        return (to_expression(h, namespace, "the output h"),)
    items = list(h)
    if len(items) < 2:
        # one output is given as an expression, as always (a list of one
        # is refused, so that a single output has one spelling)
        return (to_expression(h, namespace, "the output h"),)
    return tuple(
        to_expression(hi, namespace, f"the output h[{i}]") for i, hi in enumerate(items)
    )


def parse_input_matrix(g, namespace, n: int) -> sp.Matrix:
    """``G`` as an ``n x m`` matrix from a vector (one input) or a matrix.

    Parameters
    ----------
    g : sequence, numpy.ndarray or sympy.Matrix
    namespace : dict
        Names the strings may use.
    n : int
        Number of states.

    Returns
    -------
    sympy.Matrix

    Raises
    ------
    ModelError
        For a shape that is not ``n`` entries or ``n x m``.

    Examples
    --------
    >>> parse_input_matrix([0, 1], {}, 2)
    Matrix([
    [0],
    [1]])
    """
    if isinstance(g, sp.MatrixBase):
        rows = g.tolist()
    elif isinstance(g, np.ndarray):
        rows = g.tolist()
    elif isinstance(g, str) or not isinstance(g, Sequence):
        raise ModelError(
            f"G must be a list of {n} entries (one input) or an {n} x m matrix "
            f"(m inputs), got {type(g).__name__} {str(g)[:80]!r}"
        )
    else:
        rows = list(g)
    if not rows:
        raise ModelError(f"G is empty; give {n} entries (one per state)")
    nested = [isinstance(r, list | tuple | np.ndarray) for r in rows]
    if any(nested) and not all(nested):
        raise ModelError("G mixes scalars and rows; give a list or a matrix")
    if not all(nested):
        rows = [[r] for r in rows]
    rows = [list(r) for r in rows]
    if len({len(r) for r in rows}) != 1:
        raise ModelError("the rows of G have different lengths")
    if len(rows) != n:
        if len(rows) == 1 and len(rows[0]) == n:
            rows = [[c] for c in rows[0]]
        else:
            raise ModelError(
                f"G has {len(rows)} rows but there are {n} states; expected "
                f"shape ({n}, m)"
            )
    if not rows[0]:
        raise ModelError("G has no columns; a system needs at least one input")
    return sp.Matrix(
        [
            [to_expression(c, namespace, f"G[{i}, {j}]") for j, c in enumerate(r)]
            for i, r in enumerate(rows)
        ]
    )


def affine_split(rhs, inputs) -> tuple[list, list]:
    """``f = F(x, 0)`` and the rows of ``G = dF/du`` of an affine ``F``.

    Parameters
    ----------
    rhs : sequence of sympy.Expr
        ``F(x, u)``, one entry per state.
    inputs : sequence of sympy.Symbol
        ``u``.

    Returns
    -------
    f : list of sympy.Expr
    G : list of list of sympy.Expr

    Raises
    ------
    ModelError
        If ``F`` is not affine in ``u``; the message names the first offending
        entry and term.

    Examples
    --------
    >>> import sympy as sp
    >>> x, u = sp.symbols("x u")
    >>> affine_split([-x + x * u], [u])
    ([-x], [[x]])
    """
    f, G = [], []
    for i, Fi in enumerate(rhs):
        row = [sp.diff(Fi, u) for u in inputs]
        for u, gij in zip(inputs, row, strict=True):
            if any(gij.has(v) for v in inputs):
                terms = [
                    t
                    for t in sp.Add.make_args(sp.expand(Fi))
                    if sp.diff(t, u, 2) != 0
                    or any(sp.diff(t, u).has(v) for v in inputs)
                ]
                raise ModelError(
                    f"F[{i}] = {Fi} is not affine in the input {u}: the term "
                    f"{terms[0] if terms else Fi} is nonlinear in the inputs"
                )
        f.append(Fi.subs({u: 0 for u in inputs}))
        G.append(row)
    return f, G


def check_free_symbols(model) -> None:
    """Check that ``f``, ``G`` and ``h`` use only the states and parameters.

    Parameters
    ----------
    model : AffineSystem
        Its ``states``, ``params``, ``f``, ``G`` and ``outputs_h``.

    Raises
    ------
    ModelError
        For time, a stray symbol, or a twin of a state or parameter with other
        assumptions.
    """
    allowed = set(model.states) | set(model.params)
    h = sp.Matrix(model.outputs_h)
    for what, expr in (("f", model.f), ("G", model.G), ("h", h)):
        stray = sorted(expr.free_symbols - allowed, key=str)
        if any(s.name == "t" for s in stray):
            raise ModelError(
                f"{what} depends on time t; zdcontrol models are time-invariant"
            )
        known = {s.name for s in allowed}
        twins = [s.name for s in stray if s.name in known]
        if twins:
            raise ModelError(
                f"{what} uses a symbol {twins[0]} whose assumptions differ from "
                f"the state or parameter named {twins[0]!r}; use the same Symbol "
                "(or write the expression as a string)"
            )
        if stray:
            names = ", ".join(map(str, stray))
            raise ModelError(
                f"{what} uses {names}, which is neither a state nor a parameter; "
                "add it to `params` with a numeric value (or to `states`)"
            )
