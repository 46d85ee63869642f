"""The symbolic input-affine model ``dx/dt = f(x) + G(x) u, y = h(x)``.

:class:`AffineSystem` holds the model (its states, ``f``, ``G``, ``h``,
named parameters and signal names), its constructors and its copies with
other outputs or parameter values; its structure (Lie chain, relative
degrees, zero dynamics) is that of its base
:class:`~zdcontrol.model.affine_structure.AffineStructure`, its plant block
and Jacobians those of :class:`~zdcontrol.model.affine_plant.AffinePlant`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp

from ..base.validation import override_values
from ..exceptions import ArgumentTypeError, ModelError
from ..symbolic.iosys import TIME
from ..symbolic.names import check_distinct
from ..symbolic.parsing import to_expression
from .affine_plant import AffinePlant
from .affine_structure import AffineStructure
from .arguments import (
    as_sequence,
    as_symbol,
    check_output_names,
    check_params,
    check_signal_names,
)
from .base import require_siso
from .expressions import (
    affine_split,
    check_free_symbols,
    parse_input_matrix,
    parse_outputs,
)

__all__ = ["AffineSystem", "require_siso"]


class AffineSystem(AffineStructure, AffinePlant):
    """A symbolic input-affine system ``dx/dt = f(x) + G(x) u, y = h(x)``.

    Strings (entries of ``f``, ``G`` and ``h``) are parsed by the whitelist
    of :func:`~zdcontrol.symbolic.parsing.parse_expression` (numbers, the state and
    parameter names, ``pi``, ``E``, arithmetic and elementary functions),
    never by ``eval``; sympy expressions are checked by
    :func:`~zdcontrol.symbolic.parsing.check_expression` (real, finite, printable).

    Parameters
    ----------
    states : sequence of sympy.Symbol or str
        The state variables, in order. Strings become real symbols. Names
        must be Python identifiers (no ``[``), not ``t``, not a function or
        constant of the whitelist (``sin``, ``pi``, ``E``...), not starting
        with ``_``, and distinct from the input and output signal names (the
        plant block exposes its states as outputs next to them).
    f : sequence of sympy.Expr or str
        The drift vector field, one entry per state.
    g : sequence or matrix
        The input field(s): an ``n``-vector for one input, or an ``n x m``
        matrix (nested lists, numpy array or sympy Matrix) for ``m`` inputs.
    h : sympy.Expr or str, or a sequence of them
        The output function ``y = h(x)``; a list of ``p`` expressions for
        ``p`` outputs (a list of one is the single-output system).
    params : mapping, optional
        Named parameters (sympy Symbol or name, same naming rules as the
        states) with finite real default values. They stay symbolic in every
        derived formula until a block is built.
    name : str, optional
        Name of the system, used as the default block name.
    inputs : sequence of str, optional
        Input signal names, one per column of ``G``, used by
        :meth:`to_iosys`, :meth:`from_dynamics` and the repr; default
        ``["u"]`` for one input, ``["u[0]", ...]`` otherwise.
    output : str, default "y"
        Name of the output signal (one output).
    outputs : sequence of str, optional
        Names of the ``p`` output signals (default ``y1 .. yp`` for ``p > 1``;
        for one output, the same as ``output=``).

    Raises
    ------
    ModelError
        On shape mismatches, symbols that are neither states nor parameters,
        parameters without a finite real value, invalid, reserved or
        duplicate names, or a state named like an input or the output.
    ExpressionError
        For a string outside the whitelist (unknown names are listed with the
        known ones), complex values and unsupported sympy constructs.
    ArgumentTypeError
        If ``states``, ``f`` or ``inputs`` is not a sequence, ``params`` not a
        mapping, or ``name`` not a string.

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
        outputs: Sequence[str] | None = None,
    ):
        self.states = tuple(
            as_symbol(s, "a state") for s in as_sequence(states, "states")
        )
        if not self.states:
            raise ModelError("a system needs at least one state")
        self.params = check_params(params)
        if name is not None and not isinstance(name, str):
            raise ArgumentTypeError(f"name must be a str, got {type(name).__name__}")
        self.name = name or "plant"
        if not isinstance(output, str) or not output:
            raise ArgumentTypeError(f"output must be a non-empty str, got {output!r}")
        namespace = {str(s): s for s in (*self.states, *self.params)}
        namespace.setdefault("t", TIME)
        check_distinct(
            [s.name for s in (*self.states, *self.params)], "states and parameters"
        )

        f = as_sequence(f, "f")
        n = len(self.states)
        if len(f) != n:
            raise ModelError(f"f has {len(f)} entries but there are {n} states")
        self.f = sp.Matrix(
            [to_expression(fi, namespace, f"f[{i}]") for i, fi in enumerate(f)]
        )
        self.G = parse_input_matrix(g, namespace, n)
        self.outputs_h = parse_outputs(h, namespace)
        self.h = (
            self.outputs_h[0] if len(self.outputs_h) == 1 else sp.Matrix(self.outputs_h)
        )
        self.output_names = check_output_names(output, outputs, len(self.outputs_h))
        self.output_name = self.output_names[0]
        m = self.G.shape[1]
        if inputs is None:
            inputs = ["u"] if m == 1 else [f"u[{j}]" for j in range(m)]
        self.inputs = tuple(as_sequence(inputs, "inputs"))
        if len(self.inputs) != m:
            raise ModelError(f"G has {m} column(s) but {len(self.inputs)} input names")
        check_signal_names(self)
        check_free_symbols(self)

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
        outputs: Sequence[str] | None = None,
    ) -> AffineSystem:
        """Build an affine system from ``dx/dt = F(x, u)`` when F is affine in u.

        Parameters
        ----------
        states : sequence of sympy.Symbol or str
            The state variables.
        F : sequence of sympy.Expr or str
            The right-hand side, one entry per state, in the states, the
            inputs and the parameters. Strings are parsed by
            :func:`~zdcontrol.symbolic.parsing.parse_expression`.
        inputs : sequence of sympy.Symbol or str
            The input variables; their names become the input signal names.
        h : sympy.Expr or str
            The output function.
        params : mapping, optional
            Parameters with numeric defaults.
        name : str, optional
            System name.
        output : str, default "y"
            Output signal name.
        outputs : sequence of str, optional
            Output names when ``h`` is a list.

        Returns
        -------
        AffineSystem
            With ``f = F(x, 0)`` and ``G = dF/du``.

        Raises
        ------
        ModelError
            If F is not affine in the inputs; the message names the first
            offending entry and term.
        ExpressionError
            For a string outside the whitelist or with unknown names.

        Examples
        --------
        >>> sys = AffineSystem.from_dynamics(["x"], ["-x + x*u"], ["u"], "x")
        >>> sys.G
        Matrix([[x]])
        """
        xs = [as_symbol(s, "a state") for s in as_sequence(states, "states")]
        us = [as_symbol(u, "an input") for u in as_sequence(inputs, "inputs")]
        pars = check_params(params)
        check_distinct(
            [s.name for s in (*xs, *us, *pars)], "states, inputs and parameters"
        )
        namespace = {str(s): s for s in (*xs, *us, *pars)}
        namespace["t"] = TIME
        rhs = [
            to_expression(Fi, namespace, f"F[{i}]")
            for i, Fi in enumerate(as_sequence(F, "F"))
        ]
        f, G = affine_split(rhs, us)
        return cls(xs, f, G, h, pars, name, [u.name for u in us], output, outputs)

    @classmethod
    def from_nlsys(
        cls, sys, params: Mapping | None = None, name: str | None = None
    ) -> AffineSystem:
        """Build an affine system from a python-control plant (``ct.nlsys``).

        The plant's update and output functions are called once with
        symbolic states, inputs and parameters (:mod:`zdcontrol.model.tracing`:
        arithmetic and numpy's elementary functions are recorded, nothing is
        evaluated from strings); the right-hand side must then be affine in
        the inputs and the outputs functions of the states.

        Parameters
        ----------
        sys : control.NonlinearIOSystem
            A continuous-time plant with states. Its signal names become the
            model's (``x[0]`` becomes ``x0``), its ``params`` the model's
            named parameters.
        params : mapping of str to float, optional
            Parameter values overriding the plant's ``params``.
        name : str, optional
            Model name (default: the plant's).

        Returns
        -------
        AffineSystem

        Raises
        ------
        TracingError
            If a function cannot be traced (``math.sin``, ``float(x)``, ``if x
            > 0``, a function outside numpy's elementary ones), depends on
            time, or the output depends on the input; the message names what
            failed.
        ModelError
            If the right-hand side is not affine in the inputs, the plant is
            discrete-time or has no states.
        ArgumentTypeError
            If ``sys`` is not a ``ct.NonlinearIOSystem``.

        Examples
        --------
        >>> import control as ct, numpy as np, zdcontrol as zd
        >>> def update(t, x, u, params):
        ...     g, l = params["g"], params["l"]
        ...     return [x[1], -g / l * np.sin(x[0]) + u[0]]
        >>> pend = ct.nlsys(update, lambda t, x, u, params: x[0], states=2,
        ...                 inputs=["tau"], outputs=["q"], params={"g": 9.81, "l": 1.0})
        >>> plant = zd.AffineSystem.from_nlsys(pend)
        >>> plant.f.T, plant.G.T, plant.relative_degree().degree
        (Matrix([[x1, -g*sin(x0)/l]]), Matrix([[0, 1]]), 2)
        """
        from .tracing import trace_nlsys

        traced = trace_nlsys(sys, params)
        return cls.from_dynamics(
            traced["states"],
            traced["F"],
            traced["inputs"],
            traced["h"],
            traced["params"],
            name or traced["name"],
            traced["output"],
            traced["outputs"],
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
    def noutputs(self) -> int:
        """Number of outputs ``p``."""
        return len(self.outputs_h)

    def _namespace(self) -> dict[str, sp.Symbol]:
        names = {s.name: s for s in (*self.states, *self.params)}
        names["t"] = TIME
        return names

    def with_output(
        self, h, output: str | None = None, outputs: Sequence[str] | None = None
    ) -> AffineSystem:
        """Return the same dynamics with another output ``h``.

        Parameters
        ----------
        h : sympy.Expr or str, or a list of them
            The new output function(s) (strings are parsed through the
            whitelist of :func:`~zdcontrol.symbolic.parsing.parse_expression`).
        output : str, optional
            The output signal name (default: unchanged).
        outputs : sequence of str, optional
            The output names for a list ``h`` (default ``y1 .. yp``).

        Returns
        -------
        AffineSystem

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint().with_output("x1").relative_degree().degree
        2
        """
        one = isinstance(h, str | sp.Expr | int | float)
        default = self.output_name if one and self.noutputs == 1 else "y"
        return AffineSystem(
            self.states,
            self.f,
            self.G,
            h,
            self.params,
            self.name,
            self.inputs,
            output or default,
            outputs=None if one else outputs,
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
            A new system with the same f, G, h and the changed defaults; this
            one is left as it was.

        Raises
        ------
        ArgumentError
            If a name is not a parameter of this system, or a value is NaN or
            infinite.
        ArgumentTypeError
            If ``values`` is not a mapping or a value is not a real number.

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint().with_params(K_s=2.0).param_values["K_s"]
        2.0
        """
        overrides = values
        if kwargs:
            if values is not None and not isinstance(values, Mapping):
                raise ArgumentTypeError(
                    "values must be a dict (name -> value), got "
                    f"{type(values).__name__}"
                )
            overrides = {**dict(values or {}), **kwargs}
        new = self._values(overrides)
        return AffineSystem(
            self.states,
            self.f,
            self.G,
            list(self.outputs_h) if self.noutputs > 1 else self.h,
            new,
            self.name,
            self.inputs,
            outputs=list(self.output_names),
        )

    def _values(self, overrides) -> dict[sp.Symbol, float]:
        values = override_values(
            self.param_values, overrides, f"the parameters of {self.name}"
        )
        return {p: values[p.name] for p in self.params}

    def numeric(self, expr, params: Mapping | None = None):
        """Substitute parameter values into an expression.

        Parameters
        ----------
        expr : sympy.Expr, sympy.Matrix or str
            An expression of the states and parameters (a string is parsed
            through the whitelist).
        params : mapping, optional
            Overrides of the default values, by name.

        Returns
        -------
        sympy.Expr or Matrix

        Raises
        ------
        ArgumentError
            For an unknown parameter name or a NaN/inf value.
        ExpressionError
            For an expression zdcontrol cannot use.

        Examples
        --------
        >>> from zdcontrol.plants import pendulum
        >>> pendulum().numeric("g/l*sin(theta)")
        9.81*sin(theta)
        """
        values = {k: sp.Float(v) for k, v in self._values(params).items()}
        if isinstance(expr, sp.MatrixBase):
            matrix = expr.applyfunc(
                lambda e: to_expression(e, self._namespace(), "an entry of expr")
            )
            return matrix.xreplace(values)
        return to_expression(expr, self._namespace(), "expr").xreplace(values)

    def __eq__(self, other) -> bool:
        if not isinstance(other, AffineSystem):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def _key(self) -> tuple:
        return (
            self.states,
            tuple(self.f),
            self.G.shape,
            tuple(self.G),
            self.outputs_h,
            tuple(self.params.items()),
            self.name,
            self.inputs,
            self.output_names,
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
            f"inputs={list(self.inputs)}, "
            f"h={self.h if self.noutputs == 1 else list(self.outputs_h)}, "
            f"params={self.param_values})"
        )
