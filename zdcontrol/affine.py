"""The symbolic input-affine model ``dx/dt = f(x) + G(x) u, y = h(x)``."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cached_property

import sympy as sp

from .blocks import TIME, SymbolicIOSystem
from .exceptions import DesignError, ModelError, RelativeDegreeError
from .lie import RelativeDegree, classify_decoupling, lie_derivative

__all__ = ["AffineSystem", "require_siso"]


def _as_symbol(item, what: str) -> sp.Symbol:
    if isinstance(item, sp.Symbol):
        return item
    if isinstance(item, str) and item.isidentifier():
        return sp.Symbol(item, real=True)
    raise ModelError(f"{what} must be a sympy Symbol or an identifier, got {item!r}")


def _parse(item, namespace: dict, what: str) -> sp.Expr:
    if isinstance(item, str):
        try:
            return sp.sympify(item, locals=namespace)
        except (sp.SympifyError, SyntaxError, TypeError) as exc:
            raise ModelError(f"cannot parse {what} {item!r}: {exc}") from exc
    try:
        return sp.sympify(item)
    except sp.SympifyError as exc:
        raise ModelError(f"{what} is not a sympy expression: {item!r}") from exc


def require_siso(system, purpose: str) -> AffineSystem:
    """Check that a design gets a single-input :class:`AffineSystem` model.

    Parameters
    ----------
    system : object
        What the caller was given.
    purpose : str
        The design, for the messages (for example ``"a ZD design"``).

    Returns
    -------
    AffineSystem
        ``system`` itself.

    Raises
    ------
    DesignError
        If ``system`` is not an :class:`AffineSystem` or has several inputs.

    Examples
    --------
    >>> require_siso("plant", "a ZD design")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.DesignError: a ZD design needs an AffineSystem model, got str
    """
    if not isinstance(system, AffineSystem):
        raise DesignError(
            f"{purpose} needs an AffineSystem model, got {type(system).__name__}"
        )
    if system.ninputs != 1:
        raise DesignError(
            f"{purpose} is single-input; {system.name} has {system.ninputs} inputs"
        )
    return system


class AffineSystem:
    """A symbolic input-affine system ``dx/dt = f(x) + G(x) u, y = h(x)``.

    Parameters
    ----------
    states : sequence of sympy.Symbol or str
        The state variables, in order. Strings become real symbols.
    f : sequence of sympy.Expr or str
        The drift vector field, one entry per state.
    g : sequence or matrix
        The input field(s): an ``n``-vector for one input, or an ``n x m``
        matrix for ``m`` inputs.
    h : sympy.Expr or str
        The output function ``y = h(x)``.
    params : mapping, optional
        Named parameters (sympy Symbol or name) with numeric default values.
        They stay symbolic in every derived formula until a block is built.
    name : str, optional
        Name of the system, used as the default block name.
    inputs : sequence of str, optional
        Input names; default ``["u"]`` for one input, ``["u[0]", ...]``
        otherwise.
    output : str, default "y"
        Name of the output signal.

    Raises
    ------
    ModelError
        On shape mismatches, symbols that are neither states nor parameters,
        parameters without a finite value, or duplicate names.

    Examples
    --------
    >>> sys = AffineSystem(["x1", "x2"], ["x2", "-k*x1"], [0, 1], "x1",
    ...                    params={"k": 2.0})
    >>> sys.relative_degree().degree
    2
    """

    def __init__(
        self,
        states: Sequence,
        f: Sequence,
        g,
        h,
        params: Mapping | None = None,
        name: str | None = None,
        inputs: Sequence[str] | None = None,
        output: str = "y",
    ):
        self.states = tuple(_as_symbol(s, "a state") for s in states)
        if not self.states:
            raise ModelError("a system needs at least one state")
        self.params = self._check_params(params or {})
        self.name = name or "plant"
        self.output_name = output
        self._check_names()
        namespace = {str(s): s for s in (*self.states, *self.params)}
        namespace.setdefault("t", TIME)

        f = list(f)
        n = len(self.states)
        if len(f) != n:
            raise ModelError(f"f has {len(f)} entries but there are {n} states")
        self.f = sp.Matrix([_parse(fi, namespace, f"f[{i}]") for i, fi in enumerate(f)])
        self.G = self._parse_g(g, namespace, n)
        self.h = _parse(h, namespace, "the output h")
        if isinstance(self.h, sp.MatrixBase) or not isinstance(self.h, sp.Expr):
            raise ModelError("h must be a scalar expression (one output)")
        m = self.G.shape[1]
        if inputs is None:
            inputs = ["u"] if m == 1 else [f"u[{j}]" for j in range(m)]
        self.inputs = tuple(inputs)
        if len(self.inputs) != m:
            raise ModelError(f"G has {m} column(s) but {len(self.inputs)} input names")
        self._check_symbols()

    @classmethod
    def from_dynamics(
        cls,
        states: Sequence,
        F: Sequence,
        inputs: Sequence,
        h,
        params: Mapping | None = None,
        name: str | None = None,
        output: str = "y",
    ) -> AffineSystem:
        """Build an affine system from ``dx/dt = F(x, u)`` when F is affine in u.

        Parameters
        ----------
        states : sequence of sympy.Symbol or str
            The state variables.
        F : sequence of sympy.Expr or str
            The right-hand side, one entry per state, in the states, the
            inputs and the parameters.
        inputs : sequence of sympy.Symbol or str
            The input variables.
        h : sympy.Expr or str
            The output function.
        params : mapping, optional
            Parameters with numeric defaults.
        name : str, optional
            System name.
        output : str, default "y"
            Output signal name.

        Returns
        -------
        AffineSystem
            With ``f = F(x, 0)`` and ``G = dF/du``.

        Raises
        ------
        ModelError
            If F is not affine in the inputs; the message names the first
            offending entry and term.

        Examples
        --------
        >>> sys = AffineSystem.from_dynamics(["x"], ["-x + x*u"], ["u"], "x")
        >>> sys.G
        Matrix([[x]])
        """
        xs = [_as_symbol(s, "a state") for s in states]
        us = [_as_symbol(u, "an input") for u in inputs]
        pars = cls._check_params(params or {})
        namespace = {str(s): s for s in (*xs, *us, *pars)}
        rhs = [_parse(Fi, namespace, f"F[{i}]") for i, Fi in enumerate(F)]
        f, G = [], []
        for i, Fi in enumerate(rhs):
            row = [sp.diff(Fi, u) for u in us]
            for u, gij in zip(us, row, strict=True):
                if any(gij.has(v) for v in us):
                    terms = [
                        t
                        for t in sp.Add.make_args(sp.expand(Fi))
                        if sp.diff(t, u, 2) != 0
                        or any(sp.diff(t, u).has(v) for v in us)
                    ]
                    raise ModelError(
                        f"F[{i}] = {Fi} is not affine in the input {u}: the term "
                        f"{terms[0] if terms else Fi} is nonlinear in the inputs"
                    )
            f.append(Fi.subs({u: 0 for u in us}))
            G.append(row)
        return cls(xs, f, G, h, pars, name, [u.name for u in us], output)

    # -- validation -------------------------------------------------------
    @staticmethod
    def _check_params(params: Mapping) -> dict:
        out: dict[sp.Symbol, float] = {}
        for key, value in params.items():
            sym = _as_symbol(key, "a parameter name")
            if sym in out or any(s.name == sym.name for s in out):
                raise ModelError(f"duplicate parameter name {sym.name!r}")
            if value is None:
                raise ModelError(
                    f"parameter {sym.name!r} has no value; give it a numeric default"
                )
            try:
                val = float(value)
            except (TypeError, ValueError) as exc:
                raise ModelError(
                    f"parameter {sym.name!r} must have a numeric value, got {value!r}"
                ) from exc
            if not math.isfinite(val):
                raise ModelError(f"parameter {sym.name!r} must be finite, got {val}")
            out[sym] = val
        return out

    def _check_names(self):
        names = [s.name for s in self.states] + [p.name for p in self.params]
        dupes = sorted({x for x in names if names.count(x) > 1})
        if dupes:
            raise ModelError(
                f"duplicate name(s) {dupes}: states and parameters need distinct names"
            )
        if "t" in names:
            raise ModelError("'t' is reserved for time; rename that state or parameter")

    @staticmethod
    def _parse_g(g, namespace, n) -> sp.Matrix:
        if isinstance(g, sp.MatrixBase):
            G = sp.Matrix(g)
        else:
            rows = list(g)
            if len(rows) != n:
                raise ModelError(f"G has {len(rows)} rows but there are {n} states")
            if all(isinstance(r, list | tuple) for r in rows):
                widths = {len(r) for r in rows}
                if len(widths) != 1:
                    raise ModelError("the rows of G have different lengths")
                G = sp.Matrix(
                    [[_parse(c, namespace, "an entry of G") for c in r] for r in rows]
                )
            else:
                G = sp.Matrix([_parse(c, namespace, "an entry of G") for c in rows])
        if G.shape[0] != n:
            if G.shape[1] == n and G.shape[0] == 1:
                G = G.T
            else:
                raise ModelError(f"G has shape {G.shape}; expected ({n}, m)")
        return G

    def _check_symbols(self):
        allowed = set(self.states) | set(self.params)
        for what, expr in (("f", self.f), ("G", self.G), ("h", self.h)):
            stray = sorted(expr.free_symbols - allowed, key=str)
            if TIME in stray:
                raise ModelError(
                    f"{what} depends on time t; zdcontrol models are time-invariant"
                )
            if stray:
                names = ", ".join(map(str, stray))
                raise ModelError(
                    f"{what} uses {names}, which is neither a state nor a parameter; "
                    "add it to `params` with a numeric value (or to `states`)"
                )

    # -- basic properties -------------------------------------------------
    @property
    def nstates(self) -> int:
        """Number of states ``n``."""
        return len(self.states)

    @property
    def ninputs(self) -> int:
        """Number of inputs ``m``."""
        return self.G.shape[1]

    @property
    def state_names(self) -> list[str]:
        """State names, as used for the block signals."""
        return [s.name for s in self.states]

    @property
    def param_values(self) -> dict[str, float]:
        """Parameter defaults keyed by name."""
        return {p.name: v for p, v in self.params.items()}

    def with_output(self, h, output: str | None = None) -> AffineSystem:
        """Return the same dynamics with another output ``h``.

        Parameters
        ----------
        h : sympy.Expr or str
            The new output function.
        output : str, optional
            The output signal name (default: unchanged).

        Returns
        -------
        AffineSystem
        """
        return AffineSystem(
            self.states,
            self.f,
            self.G,
            h,
            self.params,
            self.name,
            self.inputs,
            output or self.output_name,
        )

    def with_params(self, values: Mapping | None = None, **kwargs) -> AffineSystem:
        """Return a copy with some parameter defaults changed.

        Parameters
        ----------
        values : mapping, optional
            Parameter name (or symbol) to new value.
        **kwargs
            More name=value overrides.

        Returns
        -------
        AffineSystem

        Raises
        ------
        ModelError
            If a name is not a parameter of this system.
        """
        new = dict(self.params)
        by_name = {p.name: p for p in self.params}
        for key, value in {**dict(values or {}), **kwargs}.items():
            name = key.name if isinstance(key, sp.Symbol) else str(key)
            if name not in by_name:
                raise ModelError(
                    f"{name!r} is not a parameter of {self.name}; "
                    f"known: {sorted(by_name)}"
                )
            new[by_name[name]] = value
        return AffineSystem(
            self.states,
            self.f,
            self.G,
            self.h,
            new,
            self.name,
            self.inputs,
            self.output_name,
        )

    def numeric(self, expr, params: Mapping | None = None) -> sp.Expr:
        """Substitute parameter values into an expression.

        Parameters
        ----------
        expr : sympy.Expr or Matrix
            An expression of the states and parameters.
        params : mapping, optional
            Overrides of the default values, by name.

        Returns
        -------
        sympy.Expr or Matrix
        """
        values = dict(self.params)
        by_name = {p.name: p for p in self.params}
        for key, value in (params or {}).items():
            name = key.name if isinstance(key, sp.Symbol) else str(key)
            if name not in by_name:
                raise ModelError(f"{name!r} is not a parameter of {self.name}")
            values[by_name[name]] = float(value)
        return sp.sympify(expr).xreplace({k: sp.Float(v) for k, v in values.items()})

    # -- Lie derivatives ----------------------------------------------------
    @cached_property
    def _lie_cache(self) -> list:
        return [sp.expand(self.h)]

    def lie_f(self, k: int) -> sp.Expr:
        """``L_f^k h``, eq. (6), exact and expanded (parameters symbolic).

        Parameters
        ----------
        k : int
            The order, ``k >= 0``.

        Returns
        -------
        sympy.Expr
        """
        if k < 0:
            raise ValueError(f"the order must be >= 0, got {k}")
        cache = self._lie_cache
        while len(cache) <= k:
            cache.append(lie_derivative(cache[-1], self.f, self.states))
        return cache[k]

    def lie_g(self, k: int):
        """``L_G L_f^k h``, eq. (7), simplified.

        Parameters
        ----------
        k : int
            The order of the inner ``L_f`` derivative.

        Returns
        -------
        sympy.Expr or sympy.Matrix
            A scalar for one input, a ``1 x m`` row for ``m`` inputs.
        """
        grad = sp.Matrix([self.lie_f(k)]).jacobian(self.states)
        row = (grad * self.G).applyfunc(sp.simplify)
        return row[0, 0] if self.ninputs == 1 else row

    def relative_degree(self) -> RelativeDegree:
        """The relative degree in the paper's sense, with its Case.

        Returns
        -------
        RelativeDegree
            ``degree``, ``decoupling`` (``L_G L_f^{r-1} h``), ``case`` and
            ``dbz_set``.

        Raises
        ------
        RelativeDegreeError
            If ``L_G L_f^k h`` is identically zero for every ``k < n``: the
            input never reaches the output.
        """
        return self._relative_degree

    @cached_property
    def _relative_degree(self) -> RelativeDegree:
        for k in range(self.nstates):
            term = self.lie_g(k)
            zero = term == 0 if self.ninputs == 1 else term.is_zero_matrix
            if not zero:
                case, dbz = classify_decoupling(
                    term if self.ninputs == 1 else term.norm() ** 2,
                    self.states,
                    self.params,
                )
                return RelativeDegree(k + 1, term, case, dbz)
        raise RelativeDegreeError(
            f"the output {self.h} of {self.name} has no relative degree: "
            f"L_G L_f^k h is identically zero for k = 0..{self.nstates - 1}, so the "
            "input never affects it. Choose an output that the input reaches."
        )

    # -- linearization --------------------------------------------------------
    def jacobians(self, xeq=None, ueq=None, params: Mapping | None = None):
        """Exact Jacobians ``(A, B, C)`` of the model at an operating point.

        Parameters
        ----------
        xeq : sequence of float, optional
            State at which to linearize (default: origin).
        ueq : sequence of float or float, optional
            Input at which to linearize (default: zero).
        params : mapping, optional
            Parameter overrides, by name.

        Returns
        -------
        A, B, C : sympy.Matrix
            ``A = d(f + G u)/dx``, ``B = G(x)`` and ``C = dh/dx`` at the point.
        """
        n, m = self.nstates, self.ninputs
        xeq = [0.0] * n if xeq is None else list(xeq)
        ueq = [0.0] * m if ueq is None else list(sp.Matrix([ueq]).reshape(m, 1))
        usyms = sp.symbols(f"_u0:{m}")
        rhs = self.f + self.G * sp.Matrix(usyms)
        point = dict(zip(self.states, xeq, strict=True)) | dict(
            zip(usyms, ueq, strict=True)
        )
        A = self.numeric(rhs.jacobian(self.states), params).subs(point)
        B = self.numeric(self.G, params).subs(point)
        C = self.numeric(sp.Matrix([self.h]).jacobian(self.states), params).subs(point)
        return A, B, C

    # -- blocks ---------------------------------------------------------------
    def to_iosys(
        self, params: Mapping | None = None, name: str | None = None
    ) -> SymbolicIOSystem:
        """Build the plant as a python-control nonlinear I/O system.

        Parameters
        ----------
        params : mapping, optional
            Overrides of the parameter defaults, by name. All parameters stay
            overridable at simulation time through python-control's
            ``params`` keyword.
        name : str, optional
            Block name (default: the system name).

        Returns
        -------
        SymbolicIOSystem
            States named after the state symbols, inputs ``u`` (or
            ``u[j]``), outputs ``y`` (the output name) followed by the states.
        """
        model = self.with_params(params) if params else self
        usyms = [sp.Symbol(f"_in{j}", real=True) for j in range(self.ninputs)]
        rhs = model.f + model.G * sp.Matrix(usyms)
        return SymbolicIOSystem(
            states=self.states,
            inputs=usyms,
            dynamics=list(rhs),
            outputs=[model.h, *self.states],
            params=model.params,
            state_names=self.state_names,
            input_names=list(self.inputs),
            output_names=[self.output_name, *self.state_names],
            name=name or self.name,
        )

    # -- display --------------------------------------------------------------
    def _repr_latex_(self) -> str:
        return (
            r"$\dot{x} = f(x) + G(x)\,u,\quad "
            rf"x = {sp.latex(sp.Matrix(self.states))},\quad "
            rf"f = {sp.latex(self.f)},\quad G = {sp.latex(self.G)},\quad "
            rf"y = {sp.latex(self.h)}$"
        )

    def __repr__(self) -> str:
        return (
            f"AffineSystem(name={self.name!r}, states={self.state_names}, "
            f"inputs={list(self.inputs)}, h={self.h}, params={self.param_values})"
        )
