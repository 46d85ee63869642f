"""The model interface shared by every kind of plant model.

A model describes ``dx/dt = f(x) + G(x) u, y = h(x)`` with ``n`` states,
``m`` inputs and ``p`` outputs. The structure analysis
(:func:`~zdcontrol.vector_relative_degree`), the design record
(:func:`~zdcontrol.zd_design`), the laws, the controller block and
:func:`~zdcontrol.closed_loop` read a model only through the interface of
:class:`Model` below, so a new kind of model (a numeric robot model) is a new
implementation of it, not a new pipeline.

What a model provides
---------------------
**Names and counts.** ``name``; ``states`` (sympy symbols naming the states:
the controller blocks read the plant states under these names, also for a
numeric model); ``inputs`` (input signal names, one per column of ``G``);
``output_names``; ``params`` (``{symbol: default}``, possibly empty) and the
derived ``nstates``, ``ninputs``, ``noutputs``, ``state_names`` and
``param_values``.

**Blocks and linearization.** ``to_iosys(params=None, name=None)``: the plant
as a python-control block with inputs ``inputs`` and outputs
``output_names`` then the states; ``jacobians(xeq, ueq, params)``: ``(A, B,
C)`` at an operating point (the linear baselines use them).

**The design terms**, per output ``i`` with relative degree ``r_i``:

- ``lie(i, k)``: ``L_f^k h_i`` for ``0 <= k <= r_i`` (``k < r_i`` is the
  chain of the output's derivatives, ``k = r_i`` the drift term);
- ``lie_coupling(i, k)``: the row ``L_G L_f^k h_i`` (``1 x m``), zero for
  ``k < r_i - 1`` and row ``i`` of the decoupling matrix for ``k = r_i - 1``;
- ``output_function(i)``: ``h_i`` itself.

**The tracking error.** ``output_error(i, y, yd)``: the error ``e_i`` of
output ``i`` at the output value ``y`` and the reference value ``yd``, by
default ``y - yd``. An output that is an angle read modulo ``2 pi`` (a
continuous joint's ``atan2``) is named in ``wrapped_outputs``; its error is
the wrapped difference ``atan2(sin(y - yd), cos(y - yd))`` in ``[-pi, pi]``,
so that a reference crossing ``+-pi`` leaves the error continuous. Every law
(through :class:`~zdcontrol.design.terms.Terms`), the error stages, the
integral states and the loop's error signals (``e``, ``e1`` ..) take the
error from this one hook, with numbers or with sympy expressions (the
compiled backends fuse the latter).

A *symbolic* model (``symbolic = True``, :class:`~zdcontrol.AffineSystem`)
returns sympy expressions in ``states`` and the parameter symbols: the
structure is decided exactly and the laws are sympy expressions that the
compiled backends fuse. A *numeric* model (``symbolic = False``, for
instance a URDF through Pinocchio) returns callables of the state vector
``x`` (a float array of length ``n``): ``lie(i, k)(x) -> float``,
``lie_coupling(i, k)(x) -> array (m,)``, ``output_function(i)(x) -> float``;
its structure is decided numerically at :meth:`Model.sample_states` (and
says so), and its controller blocks evaluate the same laws with a numeric
algebra at every call. A numeric model may also override

- :meth:`Model.design_values` (all terms at one state in one pass, for
  example one Pinocchio call for ``M(q)``, the drift ``qdd_0`` and the
  Jacobians);
- :meth:`Model.algebra` (the algebra its laws use, for example solving ``A u
  = b`` with ``A = M^{-1}`` as ``u = M b``, Pinocchio's RNEA for the exact
  computed torque);
- :meth:`Model.sample_states` (where the numeric decisions look, for example
  within the joint limits);
- :meth:`Model.decoupling_case` (a case known from the physics, for example
  ``det A = 1 / det M(q) > 0``: Case I).
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ..exceptions import DesignError

__all__ = ["Model", "is_model", "require_siso"]

#: The seed of every numeric decision on a model (sample states, ranks).
SEED = 20231605


class Model:
    """Base class of the models: ``dx/dt = f(x) + G(x) u, y = h(x)``.

    Subclasses set ``name``, ``states``, ``inputs``, ``output_names`` and
    ``params`` and implement :meth:`to_iosys`, :meth:`jacobians` and the
    design terms :meth:`lie`, :meth:`lie_coupling` and
    :meth:`output_function` (see the module docstring for what each returns
    for a symbolic and for a numeric model).

    Attributes
    ----------
    symbolic : bool
        True when the design terms are sympy expressions, False when they
        are numeric callables of the state.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.pendulum()
    >>> isinstance(plant, Model), plant.symbolic, plant.lie(0, 1)
    (True, True, omega)
    """

    name: str
    states: tuple
    inputs: tuple
    output_names: tuple
    params: dict
    symbolic: bool = True

    @property
    def wrapped_outputs(self) -> tuple[bool, ...]:
        """Per output, whether it is an angle whose error wraps modulo ``2 pi``.

        False for every output by default; a model whose output is read
        with ``atan2`` (a continuous joint) overrides it.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.two_link_arm().wrapped_outputs
        (False, False)
        """
        return (False,) * self.noutputs

    def output_error(self, i: int, y, yd):
        """The tracking error ``e_i`` of output ``i`` (module docstring).

        Parameters
        ----------
        i : int
            The output, from 0.
        y, yd : float or sympy.Expr
            The output's value and the reference's (both numbers, or
            either a sympy expression).

        Returns
        -------
        float or sympy.Expr
            ``y - yd``; for a wrapped output ``atan2(sin(y - yd), cos(y -
            yd))``, in ``[-pi, pi]``, in the kind of the arguments.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.pendulum().output_error(0, 3.0, -3.0)
        6.0
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> round(kinova.output_error(0, 3.0, -3.0), 12)  # 6 - 2 pi
        -0.28318530718
        """
        difference = y - yd
        if not self.wrapped_outputs[i]:
            return difference
        if isinstance(difference, sp.Basic):
            return sp.atan2(sp.sin(difference), sp.cos(difference))
        return math.atan2(math.sin(difference), math.cos(difference))

    @property
    def nstates(self) -> int:
        """Number of states ``n``."""
        return len(self.states)

    @property
    def ninputs(self) -> int:
        """Number of inputs ``m``."""
        return len(self.inputs)

    @property
    def noutputs(self) -> int:
        """Number of outputs ``p``."""
        return len(self.output_names)

    @property
    def state_names(self) -> list[str]:
        """State names, as used for the block signals."""
        return [s.name for s in self.states]

    @property
    def param_values(self) -> dict[str, float]:
        """Parameter defaults keyed by name."""
        return {p.name: v for p, v in self.params.items()}

    def to_iosys(self, params=None, name=None):
        """The plant as a python-control block (inputs, outputs, states).

        Parameters
        ----------
        params : mapping of str to float, optional
            Parameter overrides.
        name : str, optional
            Block name (default: the model's name).

        Returns
        -------
        control.InputOutputSystem
        """
        raise NotImplementedError

    def jacobians(self, xeq=None, ueq=None, params=None):
        """``(A, B, C)`` of the linearization at an operating point.

        Parameters
        ----------
        xeq, ueq : array_like, optional
            The operating point (default: the origin and zero input).
        params : mapping of str to float, optional
            Parameter overrides.

        Returns
        -------
        A, B, C : array_like
            ``n x n``, ``n x m`` and ``p x n``.
        """
        raise NotImplementedError

    def lie(self, i: int, k: int):
        """``L_f^k h_i``: a sympy expression, or a callable ``x -> float``.

        Parameters
        ----------
        i : int
            The output, from 0.
        k : int
            The order, ``0 <= k`` (a numeric model needs ``k <= r_i`` only).

        Returns
        -------
        sympy.Expr or callable
        """
        raise NotImplementedError

    def lie_coupling(self, i: int, k: int):
        """``L_G L_f^k h_i``: a ``1 x m`` sympy row, or ``x -> array (m,)``.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order of the inner ``L_f`` derivative
            (``k < r_i``; the row is zero for ``k < r_i - 1``).

        Returns
        -------
        sympy.Matrix or callable
        """
        raise NotImplementedError

    def output_function(self, i: int):
        """``h_i``: a sympy expression, or a callable ``x -> float``.

        Parameters
        ----------
        i : int
            The output, from 0.

        Returns
        -------
        sympy.Expr or callable
        """
        raise NotImplementedError

    def design_values(self, x, degrees):
        """The design terms of a numeric model at one state.

        The default calls :meth:`lie` and :meth:`lie_coupling`; a numeric
        model may compute them in one pass instead.

        Parameters
        ----------
        x : numpy.ndarray
            The state, shape ``(n,)``.
        degrees : tuple of int
            The relative degrees ``r_i``.

        Returns
        -------
        outputs : numpy.ndarray
            ``h_i(x)``, shape ``(p,)``.
        chains : tuple of numpy.ndarray
            Per output, ``L_f^k h_i(x)`` for ``k < r_i``.
        drift : numpy.ndarray
            ``L_f^{r_i} h_i(x)``, shape ``(p,)``.
        A : numpy.ndarray
            The decoupling matrix, shape ``(p, m)``.
        """
        p = len(degrees)
        outputs = np.array([self.output_function(i)(x) for i in range(p)], float)
        chains = tuple(
            np.array([self.lie(i, k)(x) for k in range(r)], dtype=float)
            for i, r in enumerate(degrees)
        )
        drift = np.array([self.lie(i, r)(x) for i, r in enumerate(degrees)], float)
        A = np.vstack(
            [np.ravel(self.lie_coupling(i, r - 1)(x)) for i, r in enumerate(degrees)]
        )
        return outputs, chains, drift, A

    def algebra(self):
        """The algebra the laws use with this model's terms.

        Returns
        -------
        Algebra or None
            None: the default of the design layer (exact sympy for a
            symbolic model, numpy for a numeric one). A numeric model may
            return its own :class:`~zdcontrol.model.algebra.NumericAlgebra`.
        """
        return None

    def sample_states(self, count: int = 16) -> np.ndarray:
        """Seeded sample states for the numeric decisions and the scales.

        Parameters
        ----------
        count : int, default 16
            How many.

        Returns
        -------
        numpy.ndarray
            Shape ``(count, n)``, uniform in ``[-2, 2]^n`` (seeded); a
            numeric model may override it (joint limits).

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.pendulum().sample_states(3).shape
        (3, 2)
        """
        rng = np.random.default_rng(SEED)
        return rng.uniform(-2.0, 2.0, (count, self.nstates))

    def decoupling_case(self) -> tuple[int, str] | None:
        """A Case of the decoupling matrix known from the model's physics.

        Returns
        -------
        tuple of (int, str) or None
            ``(case, reason)``, or None to let the structure analysis decide
            (the default).
        """
        return None

    def numeric(self, expr):
        """Substitute the parameter values into a sympy expression.

        Parameters
        ----------
        expr : sympy.Expr or sympy.Matrix

        Returns
        -------
        sympy.Expr or sympy.Matrix

        Examples
        --------
        >>> import sympy as sp, zdcontrol as zd
        >>> plant = zd.plants.pendulum()
        >>> plant.numeric(sp.Symbol("g", positive=True))
        9.81000000000000
        """
        values = {p: sp.Float(v) for p, v in self.params.items()}
        return expr.xreplace(values)


def is_model(obj: object) -> bool:
    """Whether ``obj`` is a zdcontrol model (an instance of :class:`Model`).

    Parameters
    ----------
    obj : object
        Anything.

    Returns
    -------
    bool
        True for an instance of :class:`Model` or a subclass
        (:class:`~zdcontrol.AffineSystem`, the robot and lambdified models).

    Examples
    --------
    >>> is_model("plant")
    False
    """
    return isinstance(obj, Model)


def require_siso(system, purpose: str):
    """Check that a tool that is still single-input single-output gets one.

    Parameters
    ----------
    system : object
        What the caller was given.
    purpose : str
        The tool, for the messages (for example ``"C export"``).

    Returns
    -------
    Model
        ``system`` itself.

    Raises
    ------
    DesignError
        If ``system`` is not a model, or has several inputs or outputs; the
        message names the limit (``"C export for several inputs: ..."``).

    Examples
    --------
    >>> require_siso("plant", "a ZD design")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.DesignError: a ZD design needs an AffineSystem model, got str
    """
    if not is_model(system):
        raise DesignError(
            f"{purpose} needs an AffineSystem model, got {type(system).__name__}"
        )
    for count, what in ((system.ninputs, "inputs"), (system.noutputs, "outputs")):
        if count != 1:
            raise DesignError(
                f"{purpose} for several {what}: {system.name} has {count} {what}, "
                f"and {purpose} is single-input single-output so far; the ZD "
                "family (zd_controller, zgd_controller, zg_controller, ...), "
                "closed_loop and lqr_tracker take several"
            )
    return system
