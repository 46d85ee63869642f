"""Tracing a python-control plant's numpy functions into sympy expressions.

:meth:`AffineSystem.from_nlsys <zdcontrol.AffineSystem.from_nlsys>` calls a
``ct.nlsys``'s update and output functions once, with the states, inputs,
parameters and time replaced by :class:`Traced` values: numbers that record
what is done to them. Arithmetic, ``numpy`` ufuncs (``np.sin``, ``np.exp``,
``np.sqrt``, ``np.arctan2``...) and numpy arrays of them give sympy
expressions; no string is ever evaluated. What cannot be recorded is said
with :class:`~zdcontrol.TracingError`: converting a traced value to a float
(``math.sin``, ``float(x)``, a float array), branching on it (``if x > 0``),
or a numpy function without a symbolic counterpart.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp

from ..exceptions import ArgumentTypeError, ModelError, TracingError
from ..symbolic.iosys import TIME

__all__ = ["Traced", "trace_nlsys"]

#: numpy ufuncs and the sympy functions they become.
_UNARY = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "arcsin": sp.asin,
    "arccos": sp.acos,
    "arctan": sp.atan,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "arcsinh": sp.asinh,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "absolute": sp.Abs,
    "fabs": sp.Abs,
    "sign": sp.sign,
    "negative": lambda a: -a,
    "positive": lambda a: a,
    "square": lambda a: a**2,
    "reciprocal": lambda a: 1 / a,
    "expm1": lambda a: sp.exp(a) - 1,
    "log1p": lambda a: sp.log(1 + a),
}
_BINARY = {
    "add": lambda a, b: a + b,
    "subtract": lambda a, b: a - b,
    "multiply": lambda a, b: a * b,
    "true_divide": lambda a, b: a / b,
    "divide": lambda a, b: a / b,
    "power": lambda a, b: a**b,
    "float_power": lambda a, b: a**b,
    "arctan2": sp.atan2,
    "hypot": lambda a, b: sp.sqrt(a**2 + b**2),
    "maximum": sp.Max,
    "minimum": sp.Min,
}


def _expr(value) -> sp.Expr:
    if isinstance(value, Traced):
        return value.expr
    if isinstance(value, bool | np.bool_):
        raise TracingError(
            f"a traced function used the boolean {value!r} as a number; "
            "write the model with numbers"
        )
    if isinstance(value, int | np.integer):
        return sp.Integer(int(value))
    if isinstance(value, float | np.floating):
        return sp.Float(float(value))
    if isinstance(value, sp.Expr):
        return value
    raise TracingError(
        f"a traced function combined a state with a {type(value).__name__} "
        f"({str(value)[:60]!r}); only numbers, numpy arrays and numpy functions "
        "can be traced"
    )


class Traced:
    """A number that records the operations done to it (a sympy expression).

    Parameters
    ----------
    expr : sympy.Expr
        What it stands for.

    Examples
    --------
    >>> import numpy as np, sympy as sp
    >>> x = Traced(sp.Symbol("x", real=True))
    >>> (np.sin(x) * 2 + x**2).expr
    x**2 + 2*sin(x)
    """

    __array_priority__ = 1000

    def __init__(self, expr: sp.Expr):
        self.expr = expr

    def _unary(self, name: str) -> Traced:
        return Traced(_UNARY[name](self.expr))

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            raise TracingError(
                f"numpy's {ufunc.__name__}.{method} with {sorted(kwargs)} cannot be "
                "traced; call the function on the values (np.sin(x))"
            )
        name = ufunc.__name__
        if name in _UNARY and len(inputs) == 1:
            return _apply(lambda a: _UNARY[name](_expr(a)), inputs[0])
        if name in _BINARY and len(inputs) == 2:
            return _apply2(_BINARY[name], *inputs)
        raise TracingError(
            f"numpy's {name} has no symbolic counterpart here, so the function "
            f"cannot be traced; write it with {', '.join(sorted(_UNARY))} or "
            "arithmetic"
        )

    def __add__(self, other):
        return _apply2(_BINARY["add"], self, other)

    def __radd__(self, other):
        return _apply2(_BINARY["add"], other, self)

    def __sub__(self, other):
        return _apply2(_BINARY["subtract"], self, other)

    def __rsub__(self, other):
        return _apply2(_BINARY["subtract"], other, self)

    def __mul__(self, other):
        return _apply2(_BINARY["multiply"], self, other)

    def __rmul__(self, other):
        return _apply2(_BINARY["multiply"], other, self)

    def __truediv__(self, other):
        return _apply2(_BINARY["true_divide"], self, other)

    def __rtruediv__(self, other):
        return _apply2(_BINARY["true_divide"], other, self)

    def __pow__(self, other):
        return _apply2(_BINARY["power"], self, other)

    def __rpow__(self, other):
        return _apply2(_BINARY["power"], other, self)

    def __neg__(self):
        return Traced(-self.expr)

    def __pos__(self):
        return self

    def __abs__(self):
        return Traced(sp.Abs(self.expr))

    def __float__(self):
        raise TracingError(
            f"a traced function converted {self.expr} to a float (math.sin, "
            "float(), a float array, or a library outside numpy), so it cannot be "
            "traced; use numpy functions (np.sin) and arrays of default dtype, or "
            "build the model with AffineSystem(...)"
        )

    __int__ = __float__
    __index__ = __float__
    __complex__ = __float__

    def __bool__(self):
        raise TracingError(
            f"a traced function branches on {self.expr} (if, comparisons, min/max "
            "of Python), so it cannot be traced; write it without branches (np.abs, "
            "np.maximum), or build the model with AffineSystem(...)"
        )

    def _compare(self, other):
        raise TracingError(
            f"a traced function compares {self.expr} with {other!r}, so it cannot "
            "be traced; write it without comparisons (np.maximum, np.abs) or build "
            "the model with AffineSystem(...)"
        )

    __lt__ = __le__ = __gt__ = __ge__ = _compare

    def __eq__(self, other):
        return self._compare(other)

    def __ne__(self, other):
        return self._compare(other)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Traced({self.expr})"


for _name in _UNARY:  # numpy calls these methods on object arrays
    setattr(Traced, _name, lambda self, _n=_name: self._unary(_n))
Traced.arctan2 = lambda self, other: _apply2(_BINARY["arctan2"], self, other)  # type: ignore[attr-defined]
Traced.conjugate = lambda self: self  # type: ignore[attr-defined]


def _apply(function, value):
    if isinstance(value, np.ndarray):
        return np.vectorize(lambda v: _apply(function, v), otypes=[object])(value)
    return Traced(function(value))


def _apply2(function, a, b):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.vectorize(lambda p, q: _apply2(function, p, q), otypes=[object])(
            np.asarray(a, dtype=object), np.asarray(b, dtype=object)
        )
    return Traced(function(_expr(a), _expr(b)))


def _identifier(label: str, taken: set) -> str:
    """A name for a python-control label: ``x[0]`` becomes ``x0``."""
    name = re.sub(r"\W", "", label)
    if not name or not name.isidentifier():
        name = f"s_{name}"
    if name in taken:
        raise ModelError(
            f"the signal names give the name {name!r} twice (after removing "
            f"characters that are not allowed in names from {label!r}); name the "
            "plant's states, inputs and outputs distinctly (ct.nlsys(..., "
            "states=[...], inputs=[...]))"
        )
    taken.add(name)
    return name


def _entries(result, count: int, what: str, symbols: set) -> list:
    """The traced entries of a function's result, as sympy expressions."""
    items = np.ravel(np.asarray(result, dtype=object))
    if items.size != count:
        raise TracingError(
            f"the {what} function returned {items.size} value(s), but the plant "
            f"has {count}; it must return one value per {what[:-1] or what}"
        )
    out = [_expr(v) for v in items]
    stray = set().union(*(e.free_symbols for e in out)) - symbols
    if stray:
        raise TracingError(
            f"the {what} function's result depends on {sorted(map(str, stray))}, "
            "which are not the plant's states, inputs or parameters"
        )
    return out


def _call(function, what: str, *args):
    try:
        return function(*args)
    except TracingError:
        raise
    except Exception as err:
        raise TracingError(
            f"the {what} function could not be traced: calling it with symbolic "
            f"states and inputs raised {type(err).__name__}: {str(err)[:200]}. "
            "Write it with numpy functions and arithmetic only, or build the model "
            "with AffineSystem(...)"
        ) from err


def trace_nlsys(sys: Any, params: Mapping | None = None) -> dict:
    """The sympy form of a ``ct.nlsys``'s update and output functions.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A continuous-time plant with states; its ``params`` (overridden by
        ``params``) become the model's named parameters.
    params : mapping of str to float, optional
        Parameter values (default: the system's own ``params``).

    Returns
    -------
    dict
        ``states``, ``F`` (one expression per state), ``inputs`` (symbols),
        ``h`` (one expression per output), ``outputs`` (names), ``params``
        (``{name: value}``) and ``name``: the arguments of
        :meth:`AffineSystem.from_dynamics <zdcontrol.AffineSystem.from_dynamics>`.

    Raises
    ------
    ArgumentTypeError
        If ``sys`` is not a ``ct.NonlinearIOSystem``.
    ModelError
        If it is discrete-time, has no states, or its signal names clash.
    TracingError
        If a function cannot be traced (it converts a state to a float,
        branches on it, uses a function outside numpy's elementary ones),
        depends on time, or the output depends on the input.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> pend = ct.nlsys(lambda t, x, u, p: [x[1], -np.sin(x[0]) + u[0]],
    ...                 lambda t, x, u, p: x[0], states=2, inputs=1, outputs=1)
    >>> trace_nlsys(pend)["F"]
    [x1, u0 - sin(x0)]
    """
    import control as ct

    if not isinstance(sys, ct.NonlinearIOSystem):
        raise ArgumentTypeError(
            f"sys must be a control.NonlinearIOSystem (ct.nlsys), got "
            f"{type(sys).__name__}"
        )
    if not sys.isctime():
        raise ModelError(
            f"{sys.name} is discrete-time (dt = {sys.dt}); an AffineSystem is "
            "continuous-time: give the continuous plant"
        )
    if not sys.nstates:
        raise ModelError(f"{sys.name} has no states: an AffineSystem needs states")
    taken: set = set()
    states = [sp.Symbol(_identifier(s, taken), real=True) for s in sys.state_labels]
    inputs = [sp.Symbol(_identifier(u, taken), real=True) for u in sys.input_labels]
    outputs = [_identifier(y, set()) for y in sys.output_labels]
    values = {**dict(sys.params or {}), **dict(params or {})}
    symbols = {k: sp.Symbol(_identifier(k, taken), real=True) for k in values}
    x = np.array([Traced(s) for s in states], dtype=object)
    u = np.array([Traced(s) for s in inputs], dtype=object)
    p = {k: Traced(s) for k, s in symbols.items()}
    t = Traced(TIME)
    known = {*states, *inputs, *symbols.values(), TIME}
    F = _entries(_call(sys.updfcn, "update", t, x, u, p), len(states), "update", known)
    if sys.outfcn is None:
        h = list(states)
    else:
        result = _call(sys.outfcn, "output", t, x, u, p)
        h = _entries(result, len(outputs), "output", known)
    if any(e.has(TIME) for e in (*F, *h)):
        raise TracingError(
            f"{sys.name}'s functions depend on time t: an AffineSystem is "
            "time-invariant; give the time-dependent part as a reference or input"
        )
    feedthrough = [str(y) for y, e in zip(outputs, h, strict=True) if e.has(*inputs)]
    if feedthrough:
        raise TracingError(
            f"the output(s) {feedthrough} of {sys.name} depend on the input "
            "(direct feedthrough): a ZD design needs y = h(x); give outputs of "
            "the states only"
        )
    return {
        "states": states,
        "F": F,
        "inputs": inputs,
        "h": h if len(h) > 1 else h[0],
        "outputs": outputs if len(h) > 1 else None,
        "output": outputs[0] if len(h) == 1 else "y",
        "params": {symbols[k]: v for k, v in values.items()},
        "name": sys.name,
    }
