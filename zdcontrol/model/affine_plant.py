"""The python-control side of an :class:`~zdcontrol.AffineSystem`.

:class:`AffinePlant` (a base of :class:`~zdcontrol.AffineSystem`) holds the
plant block (:meth:`~AffinePlant.to_iosys`, a
:class:`~zdcontrol.symbolic.iosys.SymbolicIOSystem`) and the exact Jacobians
at an operating point (:meth:`~AffinePlant.jacobians`, for the linear
baselines).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import sympy as sp

from ..base.validation import check_real_array
from ..exceptions import ArgumentError, ArgumentTypeError
from ..symbolic.iosys import SymbolicIOSystem
from .base import Model

__all__ = ["AffinePlant"]


class AffinePlant(Model):
    """The plant block and the Jacobians of a model.

    A base class: reads the ``states``, ``f``, ``G``, ``outputs_h``,
    ``inputs`` and ``name`` and calls the ``numeric`` and ``with_params``
    that :class:`~zdcontrol.AffineSystem` defines.
    """

    f: sp.Matrix
    G: sp.Matrix
    outputs_h: tuple
    numeric: Callable[..., Any]
    with_params: Callable[..., Any]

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
        xeq = np.zeros(n) if xeq is None else check_real_array(xeq, "xeq").ravel()
        ueq = np.zeros(m) if ueq is None else check_real_array(ueq, "ueq").ravel()
        if xeq.size != n or ueq.size != m:
            raise ArgumentError(
                f"xeq needs {n} entries and ueq {m}; got {xeq.size} and {ueq.size}"
            )
        xeq, ueq = [sp.Float(v) for v in xeq], [sp.Float(v) for v in ueq]
        usyms = sp.symbols(f"_u0:{m}")
        rhs = self.f + self.G * sp.Matrix(usyms)
        point = dict(zip(self.states, xeq, strict=True)) | dict(
            zip(usyms, ueq, strict=True)
        )
        A = self.numeric(rhs.jacobian(self.states), params).subs(point)
        B = self.numeric(self.G, params).subs(point)
        hs = sp.Matrix(self.outputs_h)
        C = self.numeric(hs.jacobian(self.states), params).subs(point)
        return A, B, C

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
