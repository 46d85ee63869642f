"""Symbolic fusion of a loop: its blocks composed into one set of expressions.

:func:`form_of` walks a closed loop (a :class:`control.InterconnectedSystem`
or a single block) and composes its blocks symbolically along the
interconnection maps:

- a :class:`~zdcontrol.SymbolicIOSystem` contributes its sympy expressions;
- a linear :class:`control.StateSpace` block (summing junctions, PID and LQR
  controllers, converted transfer functions) contributes ``A x + B u`` and
  ``C x + D u``;
- a nested interconnection is fused recursively.

Static signals are resolved in signal-flow order (an algebraic loop is a
:class:`~zdcontrol.ModelError`), which gives one right-hand side ``dx/dt =
F(t, x, p, d)`` and one output map in the loop's states ``x``, the plant
parameters ``p`` and the loop's external inputs ``d``.

:func:`fingerprint` is the loop's content as a hashable key (expressions,
matrices, parameter values, connection maps and names): the compiled-loop
cache is keyed by it, so a loop changed after its first simulation is
compiled again.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
import sympy as sp

from ..exceptions import ModelError
from ..symbolic.iosys import TIME, SymbolicIOSystem

__all__ = ["Form", "GuardSpec", "Symbols", "Unfusable", "fingerprint", "form_of"]


class Unfusable(ModelError):
    """A block the compiled backend cannot fuse, and why (a ModelError).

    Parameters
    ----------
    block : str
        The block's name.
    reason : str
        Why it cannot be fused.
    """

    def __init__(self, block: str, reason: str):
        super().__init__(f"block {block!r} {reason}")
        self.block = block
        self.reason = reason

    def __reduce__(self):
        return (type(self), (self.block, self.reason))


@dataclass
class GuardSpec:
    """A block's guard in the fused symbols (what it divides by, and where)."""

    block: str
    description: str
    tol: float
    max_ratio: float
    expr: sp.Expr
    numerator: sp.Expr
    seen: tuple
    advice: str = ""


@dataclass
class Form:
    """A system as expressions in fresh symbols: states, inputs, params, t."""

    states: list
    inputs: list
    dynamics: list
    outputs: list
    guards: list


class Symbols:
    """Fresh symbols for one fusion, and the registry of named parameters."""

    def __init__(self):
        self.count = 0
        self.params: dict[str, sp.Symbol] = {}
        self.defaults: dict[str, float] = {}

    def new(self, kind: str, n: int) -> list:
        out = [sp.Symbol(f"_{kind}{self.count + i}", real=True) for i in range(n)]
        self.count += n
        return out

    def param(self, name: str, default: float) -> sp.Symbol:
        if name not in self.params:
            self.params[name] = sp.Symbol(f"_p{len(self.params)}", real=True)
            self.defaults[name] = float(default)
        return self.params[name]


def _number(value: float) -> sp.Expr:
    value = float(value)
    return sp.Integer(int(value)) if value.is_integer() else sp.Float(value)


def _linear(row, symbols) -> sp.Expr:
    return sp.Add(*[_number(c) * s for c, s in zip(row, symbols, strict=True) if c])


def form_of(sys_: ct.InputOutputSystem, syms: Symbols) -> Form:
    """A system (a block or an interconnection) as expressions in fresh symbols.

    Parameters
    ----------
    sys_ : control.InputOutputSystem
        A :class:`~zdcontrol.SymbolicIOSystem`, a continuous-time
        :class:`control.StateSpace`, or an interconnection of those.
    syms : Symbols
        The fresh symbols of this fusion (and its parameter registry).

    Returns
    -------
    Form

    Raises
    ------
    Unfusable
        For an opaque or discrete-time block, or undeclared free symbols.
    ModelError
        For an algebraic loop or non-finite matrices.
    """
    if isinstance(sys_, ct.StateSpace):
        return _state_space_form(sys_, syms)
    if isinstance(sys_, SymbolicIOSystem):
        return _symbolic_form(sys_, syms)
    if isinstance(sys_, ct.InterconnectedSystem):
        return _fuse(sys_, syms)
    raise Unfusable(
        sys_.name,
        f"is an opaque {type(sys_).__name__} (its update/output functions are "
        "Python code with no symbolic form)",
    )


def _state_space_form(sys_: ct.StateSpace, syms: Symbols) -> Form:
    if sys_.isdtime(strict=True):
        raise Unfusable(sys_.name, "is a discrete-time system")
    A, B, C, D = (
        np.atleast_2d(np.asarray(M, dtype=float))
        for M in (sys_.A, sys_.B, sys_.C, sys_.D)
    )
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise ModelError(f"{sys_.name}: non-finite entries in its state-space matrices")
    xs, us = syms.new("x", sys_.nstates), syms.new("u", sys_.ninputs)
    dyn = [_linear(A[i], xs) + _linear(B[i], us) for i in range(sys_.nstates)]
    out = [_linear(C[i], xs) + _linear(D[i], us) for i in range(sys_.noutputs)]
    return Form(xs, us, dyn, out, [])


def _symbolic_form(sys_: SymbolicIOSystem, syms: Symbols) -> Form:
    xs = syms.new("x", len(sys_.sym_states))
    us = syms.new("u", len(sys_.sym_inputs))
    mapping = dict(zip(sys_.sym_states, xs, strict=True))
    mapping.update(zip(sys_.sym_inputs, us, strict=True))
    for psym, default in sys_.sym_params.items():
        mapping[psym] = syms.param(str(psym), sys_.params.get(str(psym), default))
    exprs = [*sys_.sym_dynamics, *sys_.sym_outputs]
    for g in sys_.guards:
        exprs += [g.expr, g.numerator]
    stray = {s for e in exprs for s in e.free_symbols} - set(mapping) - {TIME}
    if stray:
        names = sorted(map(str, stray))
        raise Unfusable(sys_.name, f"has undeclared free symbols {names}")
    dyn = [e.xreplace(mapping) for e in sys_.sym_dynamics]
    out = [e.xreplace(mapping) for e in sys_.sym_outputs]
    seen = tuple(us[sys_.guard_slice])
    guards = [
        GuardSpec(
            sys_.name,
            g.description,
            float(g.tol),
            float(g.max_ratio),
            g.expr.xreplace(mapping),
            g.numerator.xreplace(mapping),
            seen,
            g.advice,
        )
        for g in sys_.guards
    ]
    return Form(xs, us, dyn, out, guards)


def _fuse(loop: ct.InterconnectedSystem, syms: Symbols) -> Form:
    forms = [form_of(s, syms) for s in loop.syslist]
    ext = syms.new("e", loop.ninputs)
    in_syms = [s for f in forms for s in f.inputs]
    out_exprs = [e for f in forms for e in f.outputs]
    in_index = {s: j for j, s in enumerate(in_syms)}
    in_names = [f"{s.name}.{lab}" for s in loop.syslist for lab in s.input_labels]
    out_names = [f"{s.name}.{lab}" for s in loop.syslist for lab in s.output_labels]
    cmap, imap = np.asarray(loop.connect_map), np.asarray(loop.input_map)
    u_done: dict[int, sp.Expr] = {}
    y_done: dict[int, sp.Expr] = {}
    stack: list[str] = []

    def u_expr(j: int) -> sp.Expr:
        if j not in u_done:
            if in_names[j] in stack:
                cycle = [*stack[stack.index(in_names[j]) :], in_names[j]]
                raise ModelError(
                    f"algebraic loop in {loop.name}: " + " -> ".join(cycle)
                )
            stack.append(in_names[j])
            terms = [_number(c) * y_expr(k) for k, c in enumerate(cmap[j]) if c]
            terms += [_number(c) * ext[m] for m, c in enumerate(imap[j]) if c]
            stack.pop()
            u_done[j] = sp.Add(*terms)
        return u_done[j]

    def y_expr(k: int) -> sp.Expr:
        if k not in y_done:
            stack.append(out_names[k])
            y_done[k] = substitute(out_exprs[k])
            stack.pop()
        return y_done[k]

    def substitute(expr: sp.Expr) -> sp.Expr:
        needed = [s for s in expr.free_symbols if s in in_index]
        return expr.xreplace({s: u_expr(in_index[s]) for s in needed})

    dynamics = [substitute(e) for f in forms for e in f.dynamics]
    omap = np.asarray(loop.output_map)
    nout = len(out_exprs)
    outputs = []
    for row in omap:
        terms = [_number(c) * y_expr(k) for k, c in enumerate(row[:nout]) if c]
        terms += [_number(c) * u_expr(j) for j, c in enumerate(row[nout:]) if c]
        outputs.append(sp.Add(*terms))
    guards = [
        GuardSpec(
            g.block,
            g.description,
            g.tol,
            g.max_ratio,
            substitute(g.expr),
            substitute(g.numerator),
            tuple(substitute(s) for s in g.seen),
            g.advice,
        )
        for f in forms
        for g in f.guards
    ]
    states = [s for f in forms for s in f.states]
    return Form(states, ext, dynamics, outputs, guards)


def _array_key(value) -> tuple:
    array = np.asarray(value, dtype=float)
    return (array.shape, array.tobytes())


def _params_key(params) -> tuple:
    return tuple((str(k), repr(v)) for k, v in dict(params or {}).items())


def fingerprint(sys_: ct.InputOutputSystem) -> tuple:
    """The content of a system as a hashable key.

    Two systems with equal fingerprints fuse to the same compiled code: the
    key holds the type, name and signal labels of every block, the sympy
    expressions, guards and parameter values of symbolic blocks, the
    matrices of linear blocks and the connection maps of interconnections
    (recursively). An opaque block is keyed by its identity.

    Parameters
    ----------
    sys_ : control.InputOutputSystem
        A block or an interconnection.

    Returns
    -------
    tuple

    Examples
    --------
    >>> import control as ct
    >>> a = ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], name="a")
    >>> key = fingerprint(a)
    >>> a.A[0, 0] = -2.0
    >>> fingerprint(a) == key
    False
    """
    labels = (
        type(sys_).__name__,
        sys_.name,
        tuple(sys_.state_labels),
        tuple(sys_.input_labels),
        tuple(sys_.output_labels),
        _params_key(getattr(sys_, "params", None)),
    )
    if isinstance(sys_, SymbolicIOSystem):
        s = sys_.guard_slice
        return (
            *labels,
            sys_.sym_states,
            sys_.sym_inputs,
            sys_.sym_dynamics,
            sys_.sym_outputs,
            tuple(sys_.sym_params.items()),
            sys_.guards,
            (s.start, s.stop, s.step),
        )
    if isinstance(sys_, ct.StateSpace):
        matrices = tuple(_array_key(M) for M in (sys_.A, sys_.B, sys_.C, sys_.D))
        return (*labels, matrices, repr(sys_.dt))
    if isinstance(sys_, ct.InterconnectedSystem):
        maps = tuple(
            _array_key(M) for M in (sys_.connect_map, sys_.input_map, sys_.output_map)
        )
        return (*labels, maps, tuple(fingerprint(s) for s in sys_.syslist))
    return (*labels, "opaque", id(sys_))
