"""The compiled simulation backend: one fused, compiled right-hand side per loop.

:func:`compile_loop` walks a closed loop (a :class:`control.InterconnectedSystem`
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
parameters ``p`` (still overridable by name at simulation time) and the
loop's external inputs ``d``. The analytic Jacobian ``dF/dx`` comes from
sympy. All of it goes through common-subexpression elimination into Python
source that numba compiles (``cache=True``, so later processes load it from
disk) or, without numba, runs as plain scalar Python.

Integration uses SciPy: ``method="LSODA"`` runs ODEPACK's LSODA through
:func:`scipy.integrate.odeint` with the output times ``timepts`` (the same
LSODA as ``solve_ivp(method="LSODA")``, without the per-step Python loop);
other methods go through :func:`scipy.integrate.solve_ivp` with ``t_eval``
and, for the implicit ones, the analytic Jacobian.

A block the backend cannot fuse (an opaque :func:`control.nlsys` with Python
update/output functions, a discrete-time block) makes
:func:`~zdcontrol.simulate` fall back to python-control with a
:class:`FallbackWarning` that names the block.

Compiled loops are cached in memory per loop object (and per ``jit``), and
numba keeps its machine code on disk (in ``$ZDCONTROL_CACHE_DIR``, default
``~/.cache/zdcontrol``), so a new process compiles a known loop in a fraction
of a second. Compilation is reported apart from integration: a response of
the compiled backend has ``compile_time`` (seconds of compilation spent by
that call; 0.0 when the loop came from the cache) and ``integration_time``;
a :class:`CompiledLoop` has ``fuse_time`` (sympy) and ``build_time`` (numba).

Guards (:class:`~zdcontrol.blocks.Guard`) are checked at every evaluation of
the right-hand side, before anything divides by them, and at the sample
times; a failing guard raises :class:`~zdcontrol.SingularityError` with the
time and the plant state, as the python-control backend does. A non-finite
derivative or a solver failure raises :class:`~zdcontrol.SimulationError`
with the time reached.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
import tempfile
import time
import warnings
import weakref
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np
import sympy as sp
from scipy.integrate import odeint, solve_ivp
from sympy.printing.pycode import PythonCodePrinter

from .blocks import TIME, SymbolicIOSystem, singularity_error
from .exceptions import ModelError, SimulationError

__all__ = ["CompiledLoop", "FallbackWarning", "compile_loop", "numba_available"]

#: Keywords of ``solve_ivp`` that have an ``odeint`` equivalent for LSODA.
_ODEINT_KEYWORDS = {"max_step": "hmax", "min_step": "hmin", "first_step": "h0"}
#: Methods that use the analytic Jacobian.
_JACOBIAN_METHODS = ("Radau", "BDF", "LSODA")


class FallbackWarning(UserWarning):
    """The compiled backend could not fuse a loop and python-control runs it.

    Examples
    --------
    An opaque :func:`control.nlsys` block (Python functions, no symbolic
    form) cannot be fused:

    >>> import warnings, numpy as np, control as ct, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> gain = ct.nlsys(None, lambda t, x, u, p: u, inputs="v", outputs="w",
    ...                 name="gain")
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4), actuator=gain)
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     resp = zd.simulate(loop, np.linspace(0, 0.5, 11))
    >>> [w.category.__name__ for w in caught]
    ['FallbackWarning']
    >>> resp.outputs.shape
    (8, 11)
    """


class _Unfusable(ModelError):
    """A block the compiled backend cannot fuse, and why (a ModelError)."""

    def __init__(self, block: str, reason: str):
        super().__init__(f"block {block!r} {reason}")
        self.block = block


def numba_available() -> bool:
    """Whether numba can be imported (the compiled backend then uses it).

    Returns
    -------
    bool

    Examples
    --------
    >>> import importlib.util
    >>> numba_available() == (importlib.util.find_spec("numba") is not None)
    True
    """
    return importlib.util.find_spec("numba") is not None


# -- symbolic fusion ---------------------------------------------------------


@dataclass
class _GuardSpec:
    block: str
    description: str
    tol: float
    max_ratio: float
    expr: sp.Expr
    numerator: sp.Expr
    seen: tuple


@dataclass
class _Form:
    """A system as expressions in fresh symbols: states, inputs, params, t."""

    states: list
    inputs: list
    dynamics: list
    outputs: list
    guards: list


class _Symbols:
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


def _form(sys_: ct.InputOutputSystem, syms: _Symbols) -> _Form:
    if isinstance(sys_, ct.StateSpace):
        return _state_space_form(sys_, syms)
    if isinstance(sys_, SymbolicIOSystem):
        return _symbolic_form(sys_, syms)
    if isinstance(sys_, ct.InterconnectedSystem):
        return _fuse(sys_, syms)
    raise _Unfusable(
        sys_.name,
        f"is an opaque {type(sys_).__name__} (its update/output functions are "
        "Python code with no symbolic form)",
    )


def _state_space_form(sys_: ct.StateSpace, syms: _Symbols) -> _Form:
    if sys_.isdtime(strict=True):
        raise _Unfusable(sys_.name, "is a discrete-time system")
    A, B, C, D = (
        np.atleast_2d(np.asarray(M, dtype=float))
        for M in (sys_.A, sys_.B, sys_.C, sys_.D)
    )
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise ModelError(f"{sys_.name}: non-finite entries in its state-space matrices")
    xs, us = syms.new("x", sys_.nstates), syms.new("u", sys_.ninputs)
    dyn = [_linear(A[i], xs) + _linear(B[i], us) for i in range(sys_.nstates)]
    out = [_linear(C[i], xs) + _linear(D[i], us) for i in range(sys_.noutputs)]
    return _Form(xs, us, dyn, out, [])


def _symbolic_form(sys_: SymbolicIOSystem, syms: _Symbols) -> _Form:
    xs = syms.new("x", len(sys_.sym_states))
    us = syms.new("u", len(sys_.sym_inputs))
    mapping = dict(zip(sys_.sym_states, xs, strict=True))
    mapping.update(zip(sys_.sym_inputs, us, strict=True))
    for psym, default in sys_.sym_params.items():
        mapping[psym] = syms.param(str(psym), sys_.params.get(str(psym), default))
    exprs = [*sys_.sym_dynamics, *sys_.sym_outputs]
    for g in sys_.guards:
        exprs += [g.expr, sp.sympify(g.numerator)]
    stray = {s for e in exprs for s in e.free_symbols} - set(mapping) - {TIME}
    if stray:
        names = sorted(map(str, stray))
        raise _Unfusable(sys_.name, f"has undeclared free symbols {names}")
    dyn = [e.xreplace(mapping) for e in sys_.sym_dynamics]
    out = [e.xreplace(mapping) for e in sys_.sym_outputs]
    seen = tuple(us[sys_.guard_slice])
    guards = [
        _GuardSpec(
            sys_.name,
            g.description,
            float(g.tol),
            float(g.max_ratio),
            sp.sympify(g.expr).xreplace(mapping),
            sp.sympify(g.numerator).xreplace(mapping),
            seen,
        )
        for g in sys_.guards
    ]
    return _Form(xs, us, dyn, out, guards)


def _fuse(loop: ct.InterconnectedSystem, syms: _Symbols) -> _Form:
    forms = [_form(s, syms) for s in loop.syslist]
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
        _GuardSpec(
            g.block,
            g.description,
            g.tol,
            g.max_ratio,
            substitute(g.expr),
            substitute(g.numerator),
            tuple(substitute(s) for s in g.seen),
        )
        for f in forms
        for g in f.guards
    ]
    states = [s for f in forms for s in f.states]
    return _Form(states, ext, dynamics, outputs, guards)


# -- code generation ---------------------------------------------------------


class _Printer(PythonCodePrinter):
    """Python printer with round-trip float literals (17 digits)."""

    def _print_Float(self, expr):
        return repr(float(expr))


_HEADER = '''"""Generated by zdcontrol.compiled for loop {name!r}; do not edit."""

import math

import numpy as np


def _interp(t, T, row):
    n = T.shape[0]
    i = np.searchsorted(T, t)
    if i < 1:
        i = 1
    if i > n - 1:
        i = n - 1
    w = (t - T[i - 1]) / (T[i] - T[i - 1])
    return row[i - 1] * (1.0 - w) + row[i] * w
'''


def _codegen(name: str, form: _Form, param_syms: list) -> str:
    printer = _Printer({"fully_qualified_modules": True, "strict": True})
    n = len(form.states)

    def unpack(x_item, exprs, indent="    "):
        used = (
            set().union(*(sp.sympify(e).free_symbols for e in exprs))
            if exprs
            else set()
        )
        lines = [
            f"{indent}{s} = {x_item(i)}" for i, s in enumerate(form.states) if s in used
        ]
        lines += [
            f"{indent}{s} = p[{i}]" for i, s in enumerate(param_syms) if s in used
        ]
        lines += [
            f"{indent}{s} = _interp(t, T, U[{m}])"
            for m, s in enumerate(form.inputs)
            if s in used
        ]
        return lines

    def body(exprs, indent="    ", first=0):
        # With ``first`` > 0, the common subexpressions the first ``first``
        # expressions need come before the others (``lines[:split]``), so the
        # guards can be checked before anything divides by their divisor.
        repl, red = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"))
        need = set().union(*(e.free_symbols for e in red[:first])) if first else set()
        for s, e in reversed(repl):
            if s in need:
                need |= e.free_symbols
        early = [(s, e) for s, e in repl if s in need]
        late = [(s, e) for s, e in repl if s not in need]
        lines = [f"{indent}{s} = {printer.doprint(e)}" for s, e in early + late]
        return lines, [printer.doprint(e) for e in red], len(early)

    guard_exprs = [e for g in form.guards for e in (g.expr, g.numerator)]
    src = [_HEADER.format(name=name)]

    # right-hand side with the guards
    exprs = [*guard_exprs, *form.dynamics]
    lines, red, split = body(exprs, first=len(guard_exprs))
    src += ["", "def rhs(t, x, p, T, U, st):", "    st[1] = t"]
    src += unpack(lambda i: f"x[{i}]", exprs) + lines[:split]
    for gi, g in enumerate(form.guards):
        ratio = "math.inf" if math.isinf(g.max_ratio) else repr(g.max_ratio)
        src += [
            f"    _gv = {red[2 * gi]}",
            f"    _gn = {red[2 * gi + 1]}",
            f"    if not (abs(_gv) >= {g.tol!r} and abs(_gn) <= {ratio} * abs(_gv)):",
            f"        st[0] = {gi + 1}",
            "        st[2] = _gv",
            "        st[3:] = x",
            "        raise ValueError('zdcontrol: guard')",
        ]
    src += lines[split:]
    src.append(f"    out = np.empty({n})")
    src += [f"    out[{i}] = {e}" for i, e in enumerate(red[len(guard_exprs) :])]
    src += [
        f"    for i in range({n}):",
        "        if not math.isfinite(out[i]):",
        "            st[0] = -1",
        "            raise ValueError('zdcontrol: non-finite')",
        "    return out",
    ]

    # Jacobian
    # A non-smooth right-hand side (sign, Abs, Heaviside: finite-time ZD
    # activations, saturations) differentiates into DiracDelta terms, which
    # no code printer knows. They vanish away from the switching surface
    # (a set of measure zero, which the solver's Newton iterations never
    # need), so the Jacobian keeps the derivative of each smooth piece.
    jac = [
        sp.diff(f, x).replace(sp.DiracDelta, lambda *_: sp.S.Zero)
        for f in form.dynamics
        for x in form.states
    ]
    lines, red, _ = body(jac)
    src += ["", "", "def jac(t, x, p, T, U, st):"]
    src += unpack(lambda i: f"x[{i}]", jac) + lines
    src.append(f"    out = np.empty(({n}, {n}))")
    src += [f"    out[{k // n}, {k % n}] = {e}" for k, e in enumerate(red)]
    src.append("    return out")

    # outputs and guard values at the sample times
    exprs = [*form.outputs, *guard_exprs]
    lines, red, _ = body(exprs, "        ")
    src += [
        "",
        "",
        "def outputs(ts, X, p, T, U, Y, G):",
        "    for k in range(ts.shape[0]):",
    ]
    src.append("        t = ts[k]")
    src += unpack(lambda i: f"X[{i}, k]", exprs, "        ") + lines
    no = len(form.outputs)
    src += [f"        Y[{i}, k] = {e}" for i, e in enumerate(red[:no])]
    src += [f"        G[{i}, k] = {e}" for i, e in enumerate(red[no:])]
    src.append("    return 0")

    # what each guard's block saw as the plant state (for error messages)
    seen = [e for g in form.guards for e in g.seen]
    lines, red, _ = body(seen)
    src += ["", "", "def seen(t, x, p, T, U):"]
    src += unpack(lambda i: f"x[{i}]", seen) + lines
    src.append(f"    return [{', '.join(red)}]")
    return "\n".join(src) + "\n"


# -- loading (numba or plain Python) ------------------------------------------

_LOADED: dict[tuple, dict] = {}


def _cache_dir() -> str | None:
    root = os.environ.get("ZDCONTROL_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"),
        "zdcontrol",
    )
    for path in (root, os.path.join(tempfile.gettempdir(), "zdcontrol-cache")):
        try:
            os.makedirs(path, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return path
    return None


def _load(source: str, jit: bool) -> dict:
    """Import the generated source (from a file, so numba can cache it)."""
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    key = (digest, jit)
    if key in _LOADED:
        return _LOADED[key]
    modname = f"_zdcontrol_loop_{digest}"
    directory = _cache_dir() if jit else None
    if directory is not None:
        path = os.path.join(directory, modname + ".py")
        if not os.path.exists(path):
            tmp = f"{path}.{os.getpid()}.tmp"
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write(source)
            os.replace(tmp, path)
        spec = importlib.util.spec_from_file_location(modname, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[modname] = module
        spec.loader.exec_module(module)
        namespace = vars(module)
    else:
        namespace = {"__name__": modname}
        exec(compile(source, f"<zdcontrol loop {digest}>", "exec"), namespace)
    funcs = {k: namespace[k] for k in ("rhs", "jac", "outputs", "seen")}
    if jit:
        import numba

        opts = {"cache": directory is not None, "error_model": "numpy"}
        namespace["_interp"] = numba.njit(**opts)(namespace["_interp"])
        for k in ("rhs", "jac", "outputs"):
            funcs[k] = numba.njit(**opts)(funcs[k])
            namespace[k] = funcs[k]
    _LOADED[key] = funcs
    return funcs


# -- the compiled loop --------------------------------------------------------


def _tolerant_jacobian(rhs, jacf):
    """The analytic Jacobian, by forward differences where it is not finite.

    At a point where the right-hand side is continuous but not differentiable
    (``sign(e) |e|^p`` at ``e = 0``, a finite-time ZD activation) the
    analytic Jacobian divides by zero; the solver only needs an approximate
    Jacobian for its Newton iterations, so a difference quotient serves there.
    """

    def jac(t, x, *args):
        try:
            J = jacf(t, x, *args)
            if np.all(np.isfinite(J)):
                return J
        except ArithmeticError:
            pass
        f0 = np.asarray(rhs(t, x, *args), dtype=float)
        J = np.empty((x.size, x.size))
        for j in range(x.size):
            h = 1.49e-8 * max(1.0, abs(x[j]))
            step = np.array(x, dtype=float)
            step[j] += h
            J[:, j] = (np.asarray(rhs(t, step, *args), dtype=float) - f0) / h
        return J

    return jac


def _raised_inside(exc: Exception, st: np.ndarray) -> bool:
    """Whether an exception comes from evaluating the generated functions."""
    if st[0] != 0 or isinstance(exc, ArithmeticError):
        return True
    return "math domain error" in str(exc)


class CompiledLoop:
    """A loop fused into one compiled right-hand side, Jacobian and output map.

    Build it with :func:`compile_loop` (or let :func:`~zdcontrol.simulate` do
    it), which caches it per loop. It is picklable (it carries its generated
    source, not the loop), so it can be sent to worker processes.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (see :func:`compile_loop`).
    jit : bool, optional
        Use numba (default: when it is installed).

    Raises
    ------
    ModelError
        If a block cannot be fused or the loop has an algebraic loop.

    Attributes
    ----------
    name : str
        The loop's name.
    state_labels, input_labels, output_labels : list of str
        The loop's signal labels.
    param_names : list of str
        The parameters that stay overridable (by name, through ``params``).
    param_defaults : dict
        Their default values.
    jit : bool
        Whether the functions are numba-compiled.
    fuse_time : float
        Seconds spent in sympy: composing the blocks, deriving the Jacobian,
        eliminating common subexpressions and printing the source.
    build_time : float
        Seconds spent loading the source and compiling it (numba, or loading
        numba's disk cache).
    source : str
        The generated Python source.

    Examples
    --------
    >>> import pickle, numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> compiled = CompiledLoop(loop, jit=False)
    >>> compiled.nstates, compiled.output_labels
    (4, ['y', 'yd', 'e', 'u', 'x1', 'x2', 'x3', 'x4'])
    >>> compiled.param_defaults["K_s"]
    1.61
    >>> copy = pickle.loads(pickle.dumps(compiled))  # as sent to a worker
    >>> T = np.linspace(0, 1, 11)
    >>> resp = copy.simulate(T, np.zeros(4))
    >>> reference = zd.simulate(loop, T, backend="control")
    >>> bool(np.allclose(resp.outputs, reference.outputs, atol=1e-8))
    True
    """

    def __init__(self, loop: ct.InputOutputSystem, jit: bool | None = None):
        start = time.perf_counter()
        syms = _Symbols()
        form = _form(loop, syms)
        for name in syms.defaults:
            if name in getattr(loop, "params", {}):
                syms.defaults[name] = float(loop.params[name])
        self.name = loop.name
        self.state_labels = list(loop.state_labels)
        self.input_labels = list(loop.input_labels)
        self.output_labels = list(loop.output_labels)
        self.issiso = loop.issiso()
        self.param_names = list(syms.params)
        self.param_defaults = dict(syms.defaults)
        self._guards = [
            (g.block, g.description, g.tol, g.max_ratio, len(g.seen))
            for g in form.guards
        ]
        try:
            self.source = _codegen(loop.name, form, list(syms.params.values()))
        except NotImplementedError as exc:
            raise _Unfusable(
                loop.name, f"has an expression with no code printer: {exc}"
            ) from exc
        self.fuse_time = time.perf_counter() - start
        self.jit = numba_available() if jit is None else bool(jit)
        start = time.perf_counter()
        self._fn = _load(self.source, self.jit)
        self._warm_up()
        self.build_time = time.perf_counter() - start

    @property
    def compile_time(self) -> float:
        """Total compilation cost in seconds (``fuse_time + build_time``)."""
        return self.fuse_time + self.build_time

    @property
    def nstates(self) -> int:
        """Number of states of the loop."""
        return len(self.state_labels)

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_fn", None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._fn = None

    def _functions(self) -> dict:
        if self._fn is None:
            self._fn = _load(self.source, self.jit)
        return self._fn

    def _warm_up(self):
        # Compile every jitted function now, with the argument types the
        # integrators use, so that compilation is not billed to integration.
        n, m = self.nstates, len(self.input_labels)
        x, p = np.zeros(n), np.array(list(self.param_defaults.values()), dtype=float)
        T, U, st = np.array([0.0, 1.0]), np.zeros((m, 2)), np.zeros(3 + n)
        fn = self._functions()
        Y, G = (
            np.zeros((len(self.output_labels), 2)),
            np.zeros((2 * len(self._guards), 2)),
        )
        with np.errstate(all="ignore"):
            for key in ("rhs", "jac"):
                try:
                    fn[key](0.0, x, p, T, U, st)
                except (ValueError, ArithmeticError):
                    pass
            fn["outputs"](T, np.zeros((n, 2)), p, T, U, Y, G)

    def param_vector(self, params: Mapping[str, float] | None = None) -> np.ndarray:
        """The parameter vector for given overrides (by name).

        Parameters
        ----------
        params : mapping of str to float, optional
            Overrides of :attr:`param_defaults`.

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        ModelError
            For a name that is not a parameter of the loop, or a non-finite
            value.
        """
        values = dict(self.param_defaults)
        for key, value in (params or {}).items():
            if key not in values:
                raise ModelError(
                    f"unknown parameter {key!r} for {self.name}; its parameters "
                    f"are {self.param_names}"
                )
            values[key] = float(value)
        p = np.array(list(values.values()), dtype=float)
        if not np.all(np.isfinite(p)):
            raise ModelError(f"non-finite parameter values {values}")
        return p

    def input_array(self, timepts: np.ndarray, inputs) -> np.ndarray:
        """Loop inputs as a ``(ninputs, len(timepts))`` array.

        Parameters
        ----------
        timepts : numpy.ndarray
            Sample times.
        inputs : float or array_like
            A constant, an ``(ninputs,)`` vector of constants or an
            ``(ninputs, len(timepts))`` array (a 1-D array over ``timepts``
            for a single input).

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        ModelError
            For a shape that does not fit.
        """
        m, N = len(self.input_labels), len(timepts)
        U = np.asarray(inputs, dtype=float)
        if m == 0:
            return np.zeros((0, N))
        if U.ndim == 0:
            U = np.full((m, N), float(U))
        elif U.ndim == 1 and m == 1 and U.size == N:
            U = U.reshape(1, N)
        elif U.ndim == 1 and U.size == m:
            U = np.repeat(U.reshape(m, 1), N, axis=1)
        if U.shape != (m, N):
            raise ModelError(
                f"inputs of shape {np.shape(inputs)} do not fit {m} input(s) "
                f"{self.input_labels} over {N} times"
            )
        if not np.all(np.isfinite(U)):
            raise ModelError("the loop inputs contain non-finite values")
        return np.ascontiguousarray(U)

    def integrate(
        self,
        timepts,
        x0,
        p: np.ndarray,
        U: np.ndarray,
        method: str = "LSODA",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        **kwargs,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Integrate and sample states and outputs at ``timepts``.

        Parameters
        ----------
        timepts : array_like
            Increasing sample times.
        x0 : array_like
            Initial state.
        p : numpy.ndarray
            Parameter vector (:meth:`param_vector`).
        U : numpy.ndarray
            Inputs (:meth:`input_array`).
        method : str, default "LSODA"
            "LSODA" (ODEPACK through :func:`scipy.integrate.odeint`) or any
            :func:`scipy.integrate.solve_ivp` method.
        rtol, atol : float
            Solver tolerances.
        **kwargs
            More :func:`scipy.integrate.solve_ivp` keywords (``max_step``,
            ``min_step`` and ``first_step`` also work with LSODA).

        Returns
        -------
        X, Y : numpy.ndarray
            States ``(nstates, N)`` and outputs ``(noutputs, N)``.

        Raises
        ------
        SingularityError
            When a controller guard trips (its divisor gets too small).
        SimulationError
            When the solver fails or a value is not finite.
        """
        fn = self._functions()
        T = np.ascontiguousarray(timepts, dtype=float)
        x0 = np.ascontiguousarray(x0, dtype=float)
        p = np.ascontiguousarray(p, dtype=float)
        st = np.zeros(3 + self.nstates)
        args = (p, T, U, st)
        # Without numba the generated code computes with numpy scalars: an
        # overflow or a division by zero gives inf/nan, which the guards and
        # the finiteness checks turn into the library's errors.
        with np.errstate(all="ignore"):
            if self.nstates == 0:
                X = np.zeros((0, T.size))
            elif method == "LSODA" and set(kwargs) <= set(_ODEINT_KEYWORDS):
                X = self._odeint(fn, T, x0, args, rtol, atol, kwargs)
            else:
                X = self._solve_ivp(fn, T, x0, args, method, rtol, atol, kwargs)
            Y = np.zeros((len(self.output_labels), T.size))
            G = np.zeros((2 * len(self._guards), T.size))
            fn["outputs"](T, X, p, T, U, Y, G)
        self._check_samples(fn, T, X, Y, G, args)
        return X, Y

    def _odeint(self, fn, T, x0, args, rtol, atol, kwargs):
        extra = {_ODEINT_KEYWORDS[k]: v for k, v in kwargs.items() if v is not None}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                X, info = odeint(
                    fn["rhs"],
                    x0,
                    T,
                    args=args,
                    Dfun=_tolerant_jacobian(fn["rhs"], fn["jac"]),
                    tfirst=True,
                    rtol=rtol,
                    atol=atol,
                    full_output=True,
                    mxstep=100_000,
                    tcrit=T[-1:],
                    **extra,
                )
            except (ValueError, ArithmeticError) as exc:
                if not _raised_inside(exc, args[-1]):
                    raise
                raise self._failure(fn, args, exc) from None
        if info["message"] != "Integration successful.":
            tcur = np.asarray(info["tcur"])
            reached = T[0] if not np.any(tcur) else float(np.max(tcur))
            last = float(T[T <= reached][-1]) if np.any(T <= reached) else float(T[0])
            raise SimulationError(
                f"LSODA failed: {info['message']} (simulating {self.name}; last "
                f"sample reached t = {last:.6g} of {T[-1]:.6g})",
                t=last,
            )
        return np.ascontiguousarray(X.T)

    def _solve_ivp(self, fn, T, x0, args, method, rtol, atol, kwargs):
        rhs, jacf = fn["rhs"], _tolerant_jacobian(fn["rhs"], fn["jac"])
        options = dict(kwargs)
        if method in _JACOBIAN_METHODS:
            options.setdefault("jac", lambda t, x: jacf(t, x, *args))
        try:
            sol = solve_ivp(
                lambda t, x: rhs(t, x, *args),
                (T[0], T[-1]),
                x0,
                method=method,
                t_eval=T,
                rtol=rtol,
                atol=atol,
                **options,
            )
        except (ValueError, ArithmeticError) as exc:
            if not _raised_inside(exc, args[-1]):
                raise
            raise self._failure(fn, args, exc) from None
        if not sol.success:
            last = float(sol.t[-1]) if sol.t.size else float(T[0])
            raise SimulationError(
                f"solve_ivp failed: {sol.message} (simulating {self.name}; last "
                f"sample reached t = {last:.6g} of {T[-1]:.6g})",
                t=last,
            )
        return np.ascontiguousarray(sol.y)

    def _failure(self, fn, args, exc) -> Exception:
        """The library error for an exception raised inside the right-hand side."""
        st = args[-1]
        code, t = int(st[0]), float(st[1])
        if code > 0:
            return self._singularity(fn, code - 1, t, st[3:].copy(), args, (st[2],))
        what = "state derivative" if code == -1 else f"value ({exc})"
        where = f" (x = {np.array2string(st[3:], precision=6)})" if code else ""
        return SimulationError(
            f"{self.name}: non-finite {what} at t = {t:.6g}{where}", t=t
        )

    def _singularity(self, fn, gi, t, x, args, values):
        p, T, U, _ = args
        block, description, tol, max_ratio, nseen = self._guards[gi]
        start = sum(g[4] for g in self._guards[:gi])
        with np.errstate(all="ignore"):
            seen = fn["seen"](t, x, p, T, U)[start : start + nseen]
        seen = np.asarray(seen, dtype=float)
        return singularity_error(
            block, description, tol, max_ratio, t, seen, float(values[0])
        )

    def _check_samples(self, fn, T, X, Y, G, args):
        for gi, (_, _, tol, max_ratio, _) in enumerate(self._guards):
            v, n = G[2 * gi], G[2 * gi + 1]
            bad = ~((np.abs(v) >= tol) & (np.abs(n) <= max_ratio * np.abs(v)))
            if np.any(bad):
                k = int(np.argmax(bad))
                raise self._singularity(
                    fn, gi, float(T[k]), X[:, k], args, values=(float(v[k]),)
                )
        finite = np.all(np.isfinite(Y), axis=0) & np.all(np.isfinite(X), axis=0)
        if not np.all(finite):
            k = int(np.argmax(~finite))
            raise SimulationError(
                f"{self.name}: non-finite state or output at t = {T[k]:.6g}",
                t=float(T[k]),
            )

    def simulate(
        self,
        timepts,
        x0,
        inputs=0,
        method: str = "LSODA",
        rtol: float = 1e-8,
        atol: float = 1e-10,
        params: Mapping[str, float] | None = None,
        **kwargs,
    ) -> ct.TimeResponseData:
        """Simulate and return python-control's time response.

        Parameters
        ----------
        timepts : array_like
            Increasing sample times.
        x0 : array_like
            Initial state vector.
        inputs : float or array_like, default 0
            See :meth:`input_array`.
        method, rtol, atol, **kwargs
            As :meth:`integrate`.
        params : mapping, optional
            Parameter overrides by name.

        Returns
        -------
        control.TimeResponseData
            The labels of the loop; extra attributes ``backend``
            (``"compiled"``), ``compile_time`` (0.0 here: see
            :func:`~zdcontrol.simulate`) and ``integration_time`` (seconds).

        Raises
        ------
        SingularityError, SimulationError, ModelError
            As :meth:`integrate`, :meth:`param_vector`, :meth:`input_array`.
        """
        T = np.asarray(timepts, dtype=float)
        U = self.input_array(T, inputs)
        p = self.param_vector(params)
        start = time.perf_counter()
        X, Y = self.integrate(T, x0, p, U, method, rtol, atol, **kwargs)
        elapsed = time.perf_counter() - start
        return self.response(T, X, Y, U, params, elapsed)

    def response(self, T, X, Y, U, params=None, integration_time=0.0):
        """Wrap sampled arrays in a :class:`control.TimeResponseData`.

        Parameters
        ----------
        T, X, Y, U : numpy.ndarray
            Times, states, outputs and inputs.
        params : mapping, optional
            The parameter overrides used (stored on the response).
        integration_time : float, default 0.0
            Stored as ``integration_time``.

        Returns
        -------
        control.TimeResponseData
        """
        # a static loop has no state trajectory, as in python-control
        resp = ct.TimeResponseData(
            T,
            Y,
            X if self.nstates else None,
            U,
            params=dict(params or {}),
            issiso=self.issiso,
            output_labels=self.output_labels,
            input_labels=self.input_labels,
            state_labels=self.state_labels or None,
            sysname=self.name,
            title="Input/output response for " + self.name,
            transpose=False,
            return_x=False,
            squeeze=None,
            success=True,
            message=None,
        )
        resp.backend = "compiled"
        resp.compile_time = 0.0
        resp.integration_time = float(integration_time)
        return resp


# -- the per-loop cache --------------------------------------------------------

_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _compiled(loop: ct.InputOutputSystem, jit: bool | None = None):
    """The cached compiled loop, or the reason it cannot be fused.

    Returns ``(compiled, reason, spent)``: exactly one of the first two is
    None; ``spent`` is the compilation time spent by this call.
    """
    jit = numba_available() if jit is None else bool(jit)
    entry = _CACHE.setdefault(loop, {})
    if jit in entry:
        cached = entry[jit]
        return (None, cached, 0.0) if isinstance(cached, str) else (cached, None, 0.0)
    start = time.perf_counter()
    try:
        result = CompiledLoop(loop, jit=jit)
    except _Unfusable as exc:
        entry[jit] = str(exc)
        return None, str(exc), time.perf_counter() - start
    entry[jit] = result
    return result, None, time.perf_counter() - start


def compile_loop(loop: ct.InputOutputSystem, jit: bool | None = None) -> CompiledLoop:
    """Fuse and compile a loop (cached per loop object).

    Parameters
    ----------
    loop : control.InputOutputSystem
        A :func:`~zdcontrol.closed_loop` result, a hand-wired
        :func:`control.interconnect` of zdcontrol and linear python-control
        blocks, or a single such block.
    jit : bool, optional
        Use numba (default: when it is installed). ``False`` generates plain
        Python code (with common subexpressions) instead.

    Returns
    -------
    CompiledLoop
        The same object for the same loop (and ``jit``) on later calls.

    Raises
    ------
    ModelError
        If a block cannot be fused (the message names it and says why) or
        the loop has an algebraic loop.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> compiled = compile_loop(loop, jit=False)
    >>> compiled.state_labels
    ['plant_x1', 'plant_x2', 'plant_x3', 'plant_x4']
    >>> compile_loop(loop, jit=False) is compiled
    True
    """
    compiled, reason, _ = _compiled(loop, jit)
    if compiled is None:
        raise ModelError(f"cannot compile {loop.name}: {reason}")
    return compiled


def simulate_compiled(
    loop, timepts, x0, U, method, rtol, atol, params, kwargs, backend
) -> ct.TimeResponseData | None:
    """Run :func:`~zdcontrol.simulate`'s compiled path (None: fall back).

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop.
    timepts : numpy.ndarray
        Sample times.
    x0 : numpy.ndarray
        Initial state vector.
    U : float or array_like
        Loop inputs.
    method : str
        Solver method.
    rtol, atol : float
        Solver tolerances.
    params : mapping or None
        Parameter overrides.
    kwargs : dict
        More solver keywords.
    backend : str
        The requested backend (for the warning text).

    Returns
    -------
    control.TimeResponseData or None
        None when the loop cannot be fused (after a :class:`FallbackWarning`).
    """
    compiled, reason, spent = _compiled(loop, None if backend == "compiled" else False)
    if compiled is None:
        warnings.warn(
            f"backend={backend!r}: cannot compile {loop.name} ({reason}); "
            "simulating it with python-control instead",
            FallbackWarning,
            stacklevel=3,
        )
        return None
    resp = compiled.simulate(timepts, x0, U, method, rtol, atol, params, **kwargs)
    resp.compile_time = spent
    return resp
