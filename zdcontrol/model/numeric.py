"""A numeric model made from a symbolic one: the reference numeric model.

:class:`LambdifiedModel` answers the questions of the
:class:`~zdcontrol.model.base.Model` interface numerically (``symbolic =
False``): its design terms are numpy functions of the state, lambdified once
from an :class:`~zdcontrol.AffineSystem`'s Lie chain. It proves the numeric
side of the interface (a numeric model goes through the same structure
analysis, design record, laws, controller block and
:func:`~zdcontrol.closed_loop` as a symbolic one, and gives the same
commands), and it is the template of a numeric model such as a robot
through Pinocchio: implement the same methods from other numbers.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import partial

import control as ct
import numpy as np
import sympy as sp

from ..exceptions import ArgumentTypeError
from ..symbolic.names import lambdify
from .affine import AffineSystem
from .base import Model
from .structure import VectorRelativeDegree, vector_relative_degree

__all__ = ["LambdifiedModel"]


class LambdifiedModel(Model):
    """The numeric twin of an :class:`~zdcontrol.AffineSystem`.

    Parameters
    ----------
    system : AffineSystem
        The symbolic model; its parameter values are substituted.
    name : str, optional
        Model name (default: ``"<system name>_numeric"``).

    Attributes
    ----------
    system : AffineSystem
        The symbolic model it evaluates.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> arm = LambdifiedModel(zd.plants.two_link_arm())
    >>> arm.symbolic, arm.vector_relative_degree().degrees
    (False, (2, 2))
    >>> A = arm.lie_coupling(0, 1)(np.zeros(4))
    >>> A.shape
    (2,)
    """

    symbolic = False

    def __init__(self, system: AffineSystem, name: str | None = None):
        if not isinstance(system, AffineSystem):
            raise ArgumentTypeError(
                f"system must be an AffineSystem, got {type(system).__name__}"
            )
        self.system = system
        self.name = name or f"{system.name}_numeric"
        self.states = system.states
        self.inputs = system.inputs
        self.output_names = system.output_names
        self.params: dict = {}

    def _function(self, key: tuple, expr: Callable[[], sp.Basic]):
        # expr builds the expression: derived only the first time key is used
        cache = self.__dict__.setdefault("_functions", {})
        if key not in cache:
            function = lambdify(
                list(self.states), self.system.numeric(expr()), modules="numpy"
            )
            cache[key] = lambda x: np.asarray(function(*np.ravel(x)), dtype=float)
        return cache[key]

    def _dG_dx(self, j: int) -> sp.Matrix:
        return self.system.G[:, j].jacobian(list(self.states))

    def __getstate__(self):
        # the lambdified functions do not pickle; they are made again on use
        return {k: v for k, v in self.__dict__.items() if k != "_functions"}

    def lie(self, i: int, k: int):
        """``x -> L_f^k h_i(x)`` (see :meth:`Model.lie
        <zdcontrol.model.base.Model.lie>`)."""
        function = self._function(("lie", i, k), lambda: self.system.lie(i, k))
        return lambda x: float(function(x))

    def lie_coupling(self, i: int, k: int):
        """``x -> L_G L_f^k h_i(x)``, ``m`` numbers (see :meth:`Model.lie_coupling
        <zdcontrol.model.base.Model.lie_coupling>`)."""
        function = self._function(
            ("coupling", i, k), lambda: self.system.lie_coupling(i, k)
        )
        return lambda x: np.ravel(function(x))

    def output_function(self, i: int):
        """``x -> h_i(x)`` (see :meth:`Model.output_function
        <zdcontrol.model.base.Model.output_function>`)."""
        function = self._function(("output", i), lambda: self.system.output_function(i))
        return lambda x: float(function(x))

    def jacobians(self, xeq=None, ueq=None, params: Mapping | None = None):
        """``(A, B, C)`` of the symbolic model, as float arrays.

        Parameters
        ----------
        xeq, ueq : array_like, optional
        params : mapping, optional

        Returns
        -------
        A, B, C : numpy.ndarray

        Examples
        --------
        The pendulum at 0.5 rad: ``-g cos(0.5) / l`` in ``A``:

        >>> import zdcontrol as zd
        >>> A, B, C = LambdifiedModel(zd.plants.pendulum()).jacobians([0.5, 0])
        >>> A.round(3)
        array([[ 0.   ,  1.   ],
               [-8.609, -0.1  ]])
        """
        if params:
            return tuple(
                np.array(M, dtype=float)
                for M in self.system.jacobians(xeq, ueq, params)
            )
        # lambdified once: A = df/dx + sum_j u_j dG_j/dx, B = G(x), C = dh/dx
        x, u = self.system.operating_point(xeq, ueq)
        system, states = self.system, list(self.states)
        A = self._function(("df/dx",), lambda: system.f.jacobian(states))(x)
        for j, uj in enumerate(u):
            if uj:
                dG = self._function(("dG/dx", j), partial(self._dG_dx, j))
                A = A + uj * dG(x)
        B = self._function(("G",), lambda: system.G)(x)
        C = self._function(
            ("dh/dx",), lambda: sp.Matrix(system.outputs_h).jacobian(states)
        )(x)
        return A, B, C

    def decoupling_case(self) -> tuple[int, str] | None:
        """The Case of the symbolic twin, which is exact.

        Returns
        -------
        tuple of (int, str) or None
        """
        structure = vector_relative_degree(self.system)
        if structure.case is None:
            return None
        return structure.case, f"as {self.system.name} (symbolic) decides exactly"

    def vector_relative_degree(self) -> VectorRelativeDegree:
        """The structure, decided numerically (see :func:`vector_relative_degree`).

        Returns
        -------
        VectorRelativeDegree
        """
        return vector_relative_degree(self)

    def to_iosys(self, params: Mapping | None = None, name: str | None = None):
        """The plant as an opaque python-control block (numpy functions).

        Parameters
        ----------
        params : mapping, optional
            Parameter overrides.
        name : str, optional
            Block name.

        Returns
        -------
        control.NonlinearIOSystem
            Inputs, outputs then states, and states named as the symbolic
            plant's.
        """
        model = self.system if params is None else self.system.with_params(params)
        n = self.nstates
        x = sp.Matrix(self.states)
        u = sp.Matrix(sp.symbols(f"_in0:{self.ninputs}", real=True))
        values = {p: sp.Float(v) for p, v in model.params.items()}
        rhs = lambdify([x, u], list((model.f + model.G * u).xreplace(values)), "numpy")
        out = lambdify([x], [*model.outputs_h, *self.states], "numpy")

        def update(t, state, inputs, params):
            return np.array(rhs(state[:n], inputs), dtype=float).ravel()

        def output(t, state, inputs, params):
            return np.array(out(state[:n]), dtype=float).ravel()

        return ct.nlsys(
            update,
            output,
            states=self.state_names,
            inputs=list(self.inputs),
            outputs=[*self.output_names, *self.state_names],
            name=name or self.name,
        )
