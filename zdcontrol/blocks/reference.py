"""Reference generators: desired paths and their exact time derivatives."""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..base.validation import check_int, check_real
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ExpressionError,
    ReferenceSignalError,
)
from ..symbolic.display import shown
from ..symbolic.iosys import TIME, SymbolicIOSystem
from ..symbolic.normalise import DERIVATIVE_NODES, derivative_size
from ..symbolic.parsing import (
    MAX_ORDER,
    REFUSED_NAMES,
    RESERVED_NAMES,
    check_expression,
    parse_expression,
)
from ..symbolic.regularity import NONSMOOTH
from ..symbolic.signals import reference_signal_names

__all__ = ["parse_path", "reference", "smooth_step"]


def _check_order(order) -> int:
    order = check_int(order, "order", low=0)
    if order > MAX_ORDER:
        raise ArgumentError(
            f"order must be <= {MAX_ORDER} (the relative degree of the plant), "
            f"got {order}"
        )
    return order


class _AnyName(dict):
    """The parser's symbol table for paths: ``t`` is time, any other name a symbol.

    Other names are refused afterwards with the list of them, the same way
    for strings and for sympy expressions.
    """

    def __contains__(self, key) -> bool:
        return dict.__contains__(self, key) or (
            isinstance(key, str)
            and key not in RESERVED_NAMES
            and key not in REFUSED_NAMES
        )

    def __missing__(self, key: str) -> sp.Symbol:
        return sp.Symbol(key, real=True)


def parse_path(expr) -> sp.Expr:
    """The desired path ``y_d(t)`` as a checked sympy expression of ``t``.

    The one parser of reference paths: strings go through the whitelist of
    :func:`~zdcontrol.symbolic.parsing.parse_expression`, sympy expressions through
    :func:`~zdcontrol.symbolic.parsing.check_expression`; any symbol named ``t`` is
    the time symbol.

    Parameters
    ----------
    expr : str, sympy.Expr or number
        The path, for example ``"pi*sin(t)/4 + pi/4"``.

    Returns
    -------
    sympy.Expr
        The path as a function of the time symbol ``t`` alone.

    Raises
    ------
    ExpressionError
        For a string outside the whitelist, a complex value or an unsupported
        construct.
    ReferenceSignalError
        If the path depends on symbols other than ``t``.

    Examples
    --------
    >>> parse_path("sin(0.5*t)*exp(-t/5)")
    exp(-t/5)*sin(0.5*t)
    """
    if isinstance(expr, str):
        expr = parse_expression(expr, _AnyName(t=TIME), "the path")
    else:
        expr = check_expression(expr, "the path")
    expr = expr.xreplace({s: TIME for s in expr.free_symbols if s.name == "t"})
    stray = sorted(str(s) for s in expr.free_symbols - {TIME})
    if stray:
        raise ReferenceSignalError(
            f"the path {expr} has free symbols {stray}; a reference may depend on "
            "t only (substitute numbers for the other symbols)"
        )
    return expr


def reference(expr, order, name: str = "ref") -> SymbolicIOSystem:
    """A reference generator block: a desired path and its derivatives.

    Parameters
    ----------
    expr : sympy.Expr or str, or a list of them
        The desired path ``y_d(t)``, in the time symbol ``t``, for example
        ``"pi*sin(t)/4 + pi/4"``; strings are parsed by :func:`parse_path`
        (a whitelist, never ``eval``). A list of ``p >= 2`` paths makes a
        reference for ``p`` outputs, with signals ``yd1[0..r_1]``,
        ``yd2[0..r_2]``, ... (output ``i`` counted from 1).
    order : int, or a sequence of int for several paths
        Highest derivative to output (the relative degree ``r`` of the plant
        for a ZD controller of order ``r``); for several paths one order per
        path, or one for all.
    name : str, default "ref"
        Block name.

    Returns
    -------
    SymbolicIOSystem
        No inputs, no states, outputs ``yd[0] .. yd[order]`` where ``yd[k]``
        is the exact ``k``-th time derivative.

    Raises
    ------
    ExpressionError
        For a string outside the whitelist, a complex value or a construct the
        code printers cannot handle, or a path whose derivatives up to
        ``order`` are too large to take symbolically (a product of many
        factors, for example).
    ReferenceSignalError
        If the path depends on symbols other than ``t``, is not certifiably
        ``order`` times differentiable (the path or one of its derivatives up
        to ``order`` contains ``Abs``, ``sign``, ``atan2``, ``Heaviside``,
        ``DiracDelta``, ``Piecewise``, ``Min``/``Max``, ``floor``,
        ``ceiling``, ``frac``, ``Mod``...), or is not finite at ``t = 0``.
    ArgumentTypeError, ArgumentError
        If ``order`` is not an integer ``>= 0`` or ``name`` not a string.

    See Also
    --------
    smooth_step : A smooth set-point change.
    closed_loop : Where the reference is wired in.

    Examples
    --------
    >>> ref = reference("sin(t)", 2)
    >>> ref.output_labels
    ['yd[0]', 'yd[1]', 'yd[2]']
    >>> reference(["sin(t)", "cos(t)"], [1, 2]).output_labels
    ['yd1[0]', 'yd1[1]', 'yd2[0]', 'yd2[1]', 'yd2[2]']
    """
    if isinstance(expr, list | tuple):
        return _multi_reference(expr, order, name)
    order = _check_order(order)
    if not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a str, got {type(name).__name__}")
    path = parse_path(expr)
    derivs = _derivatives(path, order)
    for k, d in enumerate(derivs):
        bad = sorted({type(a).__name__ for a in d.atoms(*NONSMOOTH)})
        if bad:
            raise ReferenceSignalError(
                f"the path {path} is not certifiably {order} times differentiable: "
                f"its derivative of order {k} contains {', '.join(bad)}. A ZD "
                f"controller of order {order} needs y_d and its first {order} "
                "derivatives; use a smooth expression (see smooth_step for steps)."
            )
    block = SymbolicIOSystem(
        states=[],
        inputs=[],
        dynamics=[],
        outputs=derivs,
        output_names=reference_signal_names(order),
        name=name,
    )
    try:
        with np.errstate(all="ignore"):
            start = np.asarray(block._out_fun(0.0, [], [], []), dtype=float)
    except (ArithmeticError, ValueError):
        start = np.array([np.nan])
    if not np.all(np.isfinite(start)):
        raise ReferenceSignalError(
            f"the path {path} or one of its derivatives is not finite at t = 0: {start}"
        )
    block.path = path
    block.order = order
    return block


def _derivatives(path: sp.Expr, order: int) -> list:
    """``[y_d, y_d', ..., y_d^(order)]``, each derivative measured before it
    is taken (:func:`~zdcontrol.symbolic.normalise.derivative_size`)."""
    derivs = [path]
    for k in range(1, order + 1):
        size = derivative_size(derivs[-1], TIME)
        if size > DERIVATIVE_NODES:
            raise ExpressionError(
                f"the path {shown(path)} is too large to differentiate {order} "
                f"times symbolically: its derivative of order {k} would have more "
                f"than {DERIVATIVE_NODES} terms and operations. Give the path in "
                "a smaller form (for example a product of sines as a sum of "
                "cosines, sympy.fu or a fit), or a lower order."
            )
        derivs.append(sp.diff(derivs[-1], TIME))
    return derivs


def _multi_reference(paths, orders, name) -> SymbolicIOSystem:
    if len(paths) < 2:
        raise ReferenceSignalError(
            f"a list of paths needs at least two (one per output), got {len(paths)}; "
            "give a single path as an expression"
        )
    if isinstance(orders, list | tuple):
        orders = [_check_order(r) for r in orders]
        if len(orders) != len(paths):
            raise ReferenceSignalError(
                f"got {len(paths)} paths but {len(orders)} orders; give one order "
                "per path (or one for all)"
            )
    else:
        orders = [_check_order(orders)] * len(paths)
    blocks = [reference(path, r, name) for path, r in zip(paths, orders, strict=True)]
    outputs = [e for b in blocks for e in b.sym_outputs]
    names = [
        n for i, r in enumerate(orders) for n in reference_signal_names(r, f"yd{i + 1}")
    ]
    block = SymbolicIOSystem(
        states=[],
        inputs=[],
        dynamics=[],
        outputs=outputs,
        output_names=names,
        name=name,
    )
    block.path = tuple(b.path for b in blocks)
    block.order = tuple(orders)
    return block


def smooth_step(
    amplitude: float = 1.0, order: int = 4, rate: float = 2.0, name: str = "ref"
) -> SymbolicIOSystem:
    """A smooth step reference that an order-``n`` ZD controller can follow.

    The path is the unit-step response of the prefilter
    ``(a / (s + a))**(n + 1)``, in closed form::

        y_d(t) = A * (1 - exp(-a t) * sum_{k=0}^{n} (a t)^k / k!),  t >= 0

    Its derivatives of order ``1..n`` are zero at ``t = 0`` (the prefilter
    has relative degree ``n + 1``), so the path, extended by 0 before the
    step, is ``n`` times continuously differentiable, which is what the ZD
    law of order ``n`` needs; a plain step is not. The prefilter form was
    chosen over a polynomial transition because it is analytic for ``t > 0``
    (no breakpoint where the derivatives would need ``Piecewise``) and it is
    the form a control engineer would wire in front of a loop.

    Parameters
    ----------
    amplitude : float, default 1.0
        Final value ``A``.
    order : int, default 4
        Derivatives to output; the relative degree of the plant.
    rate : float, default 2.0
        Prefilter pole ``a`` (1/s); larger is faster. The 10-90 % rise time is
        roughly ``(n + 1) / a``.
    name : str, default "ref"
        Block name.

    Returns
    -------
    SymbolicIOSystem
        As :func:`reference`, with outputs ``yd[0] .. yd[order]``.

    Raises
    ------
    ArgumentError
        If ``rate`` is not finite and > 0, ``amplitude`` is not finite or
        ``order`` is negative.
    ArgumentTypeError
        If one of them is not a real number (``order``: an integer).

    Examples
    --------
    >>> step = smooth_step(1.0, order=2, rate=5.0)
    >>> [float(v) for v in step.output(0.0, [], [])]
    [0.0, 0.0, 0.0]
    """
    rate = check_real(rate, "rate", low=0, low_open=True)
    amplitude = check_real(amplitude, "amplitude")
    order = _check_order(order)
    a = sp.Float(rate)
    poly = sum((a * TIME) ** k / sp.factorial(k) for k in range(order + 1))
    path = sp.Float(amplitude) * (1 - sp.exp(-a * TIME) * poly)
    return reference(path, order, name=name)
