"""The structure of an :class:`~zdcontrol.AffineSystem`: its Lie chain and degrees.

:class:`AffineStructure` (a base of :class:`~zdcontrol.AffineSystem`) holds
the design terms of the model interface (:meth:`~AffineStructure.lie`,
:meth:`~AffineStructure.lie_coupling`, :meth:`~AffineStructure.output_function`,
read from the model's one :class:`~zdcontrol.model.chain.LieChain`), their
one-output views (``lie_f``, ``lie_g``) and what they decide: the relative
degrees and the zero dynamics.
"""

from __future__ import annotations

import sympy as sp

from ..exceptions import ModelError
from ..symbolic.lie import check_order, tidy
from .base import Model
from .chain import LieChain
from .structure import (
    RelativeDegree,
    VectorRelativeDegree,
    relative_degree,
    vector_relative_degree,
)
from .zero_dynamics import zero_dynamics

__all__ = ["AffineStructure"]


class AffineStructure(Model):
    """The Lie derivatives, relative degrees and zero dynamics of a model.

    A base class: reads the ``states``, ``f``, ``G``, ``outputs_h`` and
    ``name`` that :class:`~zdcontrol.AffineSystem` sets.
    """

    f: sp.Matrix
    G: sp.Matrix
    outputs_h: tuple

    def _require_one_output(self, what: str) -> None:
        if self.noutputs != 1:
            raise ModelError(
                f"{what} is defined for one output; {self.name} has {self.noutputs} "
                "outputs: use vector_relative_degree() (zd_controller and "
                "zgd_controller accept several outputs)"
            )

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
