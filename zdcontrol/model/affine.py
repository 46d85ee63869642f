"""The symbolic input-affine model ``dx/dt = f(x) + G(x) u, y = h(x)``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from ..base.validation import check_real_array, override_values
from ..exceptions import ArgumentError, ArgumentTypeError, ModelError
from ..symbolic.iosys import TIME, SymbolicIOSystem
from ..symbolic.lie import check_order, tidy
from ..symbolic.names import check_distinct
from ..symbolic.parsing import to_expression
from .arguments import (
    as_sequence,
    as_symbol,
    check_output_names,
    check_params,
    check_signal_names,
)
from .base import Model, require_siso
from .chain import LieChain
from .expressions import (
    affine_split,
    check_free_symbols,
    parse_input_matrix,
    parse_outputs,
)
from .structure import (
    RelativeDegree,
    VectorRelativeDegree,
    relative_degree,
    vector_relative_degree,
)
from .zero_dynamics import zero_dynamics

__all__ = ["AffineSystem", "require_siso"]


class AffineSystem(Model):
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

    def _require_one_output(self, what: str) -> None:
        if self.noutputs != 1:
            raise ModelError(
                f"{what} is defined for one output; {self.name} has {self.noutputs} "
                "outputs: use vector_relative_degree() (zd_controller and "
                "zgd_controller accept several outputs)"
            )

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

    # -- design terms (the Model interface) ------------------------------------
    def output_function(self, i: int) -> sp.Expr:
        """``h_i``, the ``i``-th output expression, counted from 0 (parameters
        symbolic; see :meth:`Model.output_function
        <zdcontrol.model.base.Model.output_function>`).

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint(output="nonlinear").output_function(0)
        x1**2 + x3**2
        """
        return self.outputs_h[i]

    @property
    def _chain(self) -> LieChain:
        """The model's one Lie chain (made on first use)."""
        if "_lie_chain" not in self.__dict__:
            self.__dict__["_lie_chain"] = LieChain(
                self.states, self.f, self.G, self.outputs_h
            )
        return self.__dict__["_lie_chain"]

    def lie(self, i: int, k: int) -> sp.Expr:
        """``L_f^k h_i``, eq. (6), exact (parameters symbolic), cached.

        The one Lie chain of the model (:class:`~zdcontrol.model.chain.LieChain`):
        every design and analysis reads it.

        Parameters
        ----------
        i : int
            The output, from 0.
        k : int
            The order, ``k >= 0``.

        Returns
        -------
        sympy.Expr

        Examples
        --------
        >>> from zdcontrol.plants import two_link_arm
        >>> two_link_arm().lie(1, 1)
        dq2
        """
        return self._chain.lie(i, check_order(k))

    def lie_coupling(self, i: int, k: int) -> sp.Matrix:
        """``L_G L_f^k h_i``, the ``1 x m`` row of eq. (7), expanded.

        Parameters
        ----------
        i : int
            The output, from 0.
        k : int
            The order of the inner ``L_f`` derivative.

        Returns
        -------
        sympy.Matrix
            Shape ``(1, m)``.

        Examples
        --------
        >>> from zdcontrol.plants import pendulum
        >>> pendulum().lie_coupling(0, 1)
        Matrix([[1/(l**2*m)]])
        """
        return self._chain.coupling(i, check_order(k))

    def lie_f(self, k: int) -> sp.Expr:
        """``L_f^k h`` of the one output, eq. (6) (see :meth:`lie`).

        Parameters
        ----------
        k : int
            The order, ``k >= 0``.

        Returns
        -------
        sympy.Expr

        Raises
        ------
        ArgumentTypeError, ArgumentError
            If ``k`` is not an integer ``>= 0``.
        ModelError
            For a model with several outputs (use :meth:`lie`).

        Examples
        --------
        >>> from zdcontrol.plants import pendulum
        >>> pendulum().lie_f(1)
        omega
        """
        k = check_order(k)
        self._require_one_output("lie_f")
        return self.lie(0, k)

    def lie_g(self, k: int):
        """``L_G L_f^k h`` of the one output, eq. (7), in a tidy (factored) form.

        A term that a numeric zero test at seeded random points (of the states
        and the parameters) finds zero is returned as ``0``; the test
        evaluates in 30 and 60 digits, so an identically zero expression is
        told from a non-zero one without any symbolic simplification.

        Parameters
        ----------
        k : int
            The order of the inner ``L_f`` derivative.

        Returns
        -------
        sympy.Expr or sympy.Matrix
            A scalar for one input, a ``1 x m`` row for ``m`` inputs.

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint(output="nonlinear").lie_g(1)
        2*K_g*K_m*(x1 - x3)/(J_h*R_m)
        """
        self._require_one_output("lie_g")
        row = self.lie_coupling(0, check_order(k)).applyfunc(tidy)
        return row[0, 0] if self.ninputs == 1 else row

    def relative_degree(self) -> RelativeDegree:
        """The relative degree in the paper's sense, with its Case.

        The one-output view of :meth:`vector_relative_degree` (see
        :func:`~zdcontrol.model.structure.relative_degree`). "Identically
        zero" is decided with the model's parameter values substituted, by a
        numeric zero test at seeded random points: a coupling that vanishes at
        the model's values makes the degree higher. The Case is decided on the
        decoupling term with the values substituted.

        Returns
        -------
        RelativeDegree
            ``degree``, ``decoupling`` (``L_G L_f^{r-1} h``), ``case``,
            ``dbz_set`` and ``statement``.

        Raises
        ------
        ModelError
            For a model with several outputs.
        RelativeDegreeError
            If ``L_G L_f^k h`` is zero for every ``k < n`` at the model's
            values: the input never reaches the output.

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint(output="x1").relative_degree().degree
        2
        """
        self._require_one_output("relative_degree()")
        return relative_degree(self)

    def vector_relative_degree(self) -> VectorRelativeDegree:
        """The relative degrees and the decoupling matrix (any number of outputs).

        See :func:`zdcontrol.model.structure.vector_relative_degree`.

        Returns
        -------
        VectorRelativeDegree

        Examples
        --------
        >>> from zdcontrol.plants import two_link_arm
        >>> two_link_arm().vector_relative_degree().degrees
        (2, 2)
        """
        return vector_relative_degree(self)

    def zero_dynamics(self, at=None):
        """The zero dynamics: dimension, linearized eigenvalues, phase verdict.

        See :func:`zdcontrol.model.zero_dynamics.zero_dynamics`.

        Parameters
        ----------
        at : sequence of float, optional
            The operating point (an equilibrium for some input); default the
            origin.

        Returns
        -------
        ZeroDynamics

        Examples
        --------
        >>> from zdcontrol.plants import flexible_joint
        >>> flexible_joint().zero_dynamics().dimension
        0
        """
        return zero_dynamics(self, at)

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

    # -- linearization --------------------------------------------------------
    def operating_point(self, xeq=None, ueq=None) -> tuple[np.ndarray, np.ndarray]:
        """A state and an input checked as an operating point (zeros by default).

        Parameters
        ----------
        xeq : sequence of float, optional
            The state (default: origin).
        ueq : sequence of float or float, optional
            The input (default: zero).

        Returns
        -------
        xeq, ueq : numpy.ndarray
            Flat float arrays of ``nstates`` and ``ninputs`` entries.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For a wrong number of entries or a value that is not a finite real.

        Examples
        --------
        >>> from zdcontrol.plants import pendulum
        >>> pendulum().operating_point([0.1, 0])
        (array([0.1, 0. ]), array([0.]))
        """
        n, m = self.nstates, self.ninputs
        xeq = np.zeros(n) if xeq is None else check_real_array(xeq, "xeq").ravel()
        ueq = np.zeros(m) if ueq is None else check_real_array(ueq, "ueq").ravel()
        if xeq.size != n or ueq.size != m:
            raise ArgumentError(
                f"xeq needs {n} entries and ueq {m}; got {xeq.size} and {ueq.size}"
            )
        return xeq, ueq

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
        xeq, ueq = self.operating_point(xeq, ueq)
        xeq, ueq = [sp.Float(v) for v in xeq], [sp.Float(v) for v in ueq]
        usyms = sp.symbols(f"_u0:{self.ninputs}")
        rhs = self.f + self.G * sp.Matrix(usyms)
        point = dict(zip(self.states, xeq, strict=True)) | dict(
            zip(usyms, ueq, strict=True)
        )
        A = self.numeric(rhs.jacobian(self.states), params).subs(point)
        B = self.numeric(self.G, params).subs(point)
        hs = sp.Matrix(self.outputs_h)
        C = self.numeric(hs.jacobian(self.states), params).subs(point)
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
            States named after the state symbols, inputs named by
            :attr:`inputs` (``u`` by default), outputs ``y`` (the output name)
            followed by the states.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For an unknown parameter name, a bad value or a non-string name.

        Examples
        --------
        >>> from zdcontrol.plants import pendulum
        >>> block = pendulum().to_iosys()
        >>> block.input_labels, block.output_labels
        (['u'], ['y', 'theta', 'omega'])
        """
        if name is not None and not isinstance(name, str):
            raise ArgumentTypeError(f"name must be a str, got {type(name).__name__}")
        model = self if params is None else self.with_params(params)
        usyms = [sp.Symbol(f"_in{j}", real=True) for j in range(self.ninputs)]
        rhs = model.f + model.G * sp.Matrix(usyms)
        return SymbolicIOSystem(
            states=self.states,
            inputs=usyms,
            dynamics=list(rhs),
            outputs=[*model.outputs_h, *self.states],
            params=model.params,
            state_names=self.state_names,
            input_names=list(self.inputs),
            output_names=[*self.output_names, *self.state_names],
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
            f"inputs={list(self.inputs)}, "
            f"h={self.h if self.noutputs == 1 else list(self.outputs_h)}, "
            f"params={self.param_values})"
        )
