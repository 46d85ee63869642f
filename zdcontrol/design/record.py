"""The ZD design record: ``A(x) u + J(x, t) = 0`` derived from a model.

One record for any number of outputs and inputs (:class:`ZDDesign`, built by
:func:`zd_design`). It keeps, per output, the degree, the order of the ZD
polynomial, the lambdas, the coefficients, the reference symbols and names,
the error and ``J_i`` (:class:`OutputDesign`), and the ``p x m``
decoupling matrix ``A``. The single-output names (``degree``, ``lambdas``,
``J``, ...) are the one output's values for ``p = 1`` and the per-output
tuples (``A`` and ``J`` as matrices) for ``p > 1``, the way python-control
squeezes a SISO system's results.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import sympy as sp

from ..base.docstrings import FIELDS, shared
from ..base.validation import check_int
from ..exceptions import ArgumentTypeError, DesignError
from ..model.base import is_model
from ..model.structure import VectorRelativeDegree, vector_relative_degree
from ..model.summary import html_table, numbers, structure_rows, summary_text
from ..model.zero_dynamics import warn_zero_dynamics
from ..symbolic.signals import reference_names, reference_symbols
from .lambdas import check_lambdas, zd_coefficients
from .terms import integral_sum, model_terms, residual

__all__ = ["MIMODesign", "OutputDesign", "ZDDesign", "mimo_design", "zd_design"]


@shared(fields=FIELDS)
@dataclass(frozen=True)
class OutputDesign:
    """One output's part of a ZD design.

    %(fields)s
    name : str
        The output signal name.
    degree : int
        Its relative degree ``r``.
    order : int
        The order ``n >= r`` of its ZD polynomial (``n - r`` integrals of the
        error complete it).
    lambdas : tuple of float
        ``n`` design parameters, minus the error poles.
    coefficients : tuple of float
        ``c_1 .. c_n``, the elementary symmetric polynomials of the lambdas.
    reference_symbols : tuple of sympy.Symbol
        The symbols of ``yd^{(0)} .. yd^{(r)}`` in the laws.
    reference_names : tuple of str
        Their signal names.
    error : sympy.Expr or None
        ``h - yd^{(0)}`` (symbolic model; None for a numeric one).
    J : sympy.Expr or None
        ``J`` of eq. (15) for this output (see :mod:`zdcontrol.design.terms`).
    """

    name: str
    degree: int
    order: int
    lambdas: tuple
    coefficients: tuple
    reference_symbols: tuple
    reference_names: tuple
    error: Any
    J: Any


def _squeeze(values: tuple, matrix: bool = False):
    if len(values) == 1:
        return values[0]
    return sp.ImmutableMatrix(values) if matrix else values


def _squeezed(field: str, doc: str, matrix: bool = False) -> property:
    """A view of one field of every output, squeezed for one output."""
    return property(
        lambda self: _squeeze(tuple(getattr(o, field) for o in self.outputs), matrix),
        doc=doc,
    )


@dataclass(frozen=True)
class ZDDesign:
    """The symbolic ingredients shared by the ZD-type laws, for any ``p x m``.

    Build it with :func:`zd_design`. The fields are the model, one
    :class:`OutputDesign` per output, the decoupling matrix and the Case;
    the other attributes are views of them.

    Parameters
    ----------
    system : Model
        The model the controller is designed on.
    outputs : tuple of OutputDesign
        Per output.
    decoupling_matrix : sympy.ImmutableMatrix or callable
        ``A(x)``, ``p x m`` (symbolic parameters; a callable ``x -> array``
        for a numeric model).
    case : int or None
        1, 2 or None when undecided (see :class:`~zdcontrol.RelativeDegree`).
    structure : VectorRelativeDegree
        The structure analysis the design rests on.

    Attributes
    ----------
    degree, order : int or tuple of int
        ``r`` and the order of the ZD polynomial; per output for ``p > 1``.
    degrees, orders : tuple of int
        Always per output.
    lambdas, coefficients : tuple
        The lambdas and ``c_1 .. c_n`` of eq. (5); one tuple per output for
        ``p > 1``.
    decoupling : sympy.Expr or sympy.Matrix
        ``a(x) = L_G L_f^{r-1} h`` for one input and one output, else the
        matrix ``A(x)``.
    J : sympy.Expr or sympy.Matrix
        ``J(x, t)`` of eq. (15) in the states and the reference symbols, with
        ``c_1 .. c_r``; the column of the ``J_i`` for ``p > 1``.
    error : sympy.Expr or sympy.Matrix
        ``e = h(x) - yd[0]``; the column of the ``e_i`` for ``p > 1``.
    errors : tuple
        Always per output.
    reference_symbols, reference_names : tuple
        ``yd0 .. ydr`` and ``yd[0] .. yd[r]``; per output (``yd<i>_<k>``,
        ``yd<i>[k]``) for ``p > 1``.

    Examples
    --------
    With all ``lambda_i = 10`` the coefficients are those of ``(s + 10)^4``:

    >>> import zdcontrol as zd
    >>> design = zd.zd_design(zd.plants.flexible_joint(), 10)
    >>> design.degree, design.case, design.lambdas
    (4, 1, (10.0, 10.0, 10.0, 10.0))
    >>> design.coefficients
    (40.0, 600.0, 4000.0, 10000.0)
    >>> design.reference_symbols
    (yd0, yd1, yd2, yd3, yd4)
    >>> design.error
    x1 + x3 - yd0

    Two outputs: the same names hold one entry per output.

    >>> d = zd.zd_design(zd.plants.two_link_arm(), [[3, 4], [5, 6]])
    >>> d.degree, d.coefficients, d.decoupling.shape
    ((2, 2), ((7.0, 12.0), (11.0, 30.0)), (2, 2))
    """

    system: Any
    outputs: tuple
    decoupling_matrix: Any
    case: int | None
    structure: VectorRelativeDegree

    degrees = property(
        lambda self: tuple(o.degree for o in self.outputs),
        doc="The relative degrees, per output.",
    )
    orders = property(
        lambda self: tuple(o.order for o in self.outputs),
        doc="The orders of the ZD polynomials, per output.",
    )
    errors = property(
        lambda self: tuple(o.error for o in self.outputs),
        doc="``h_i - yd_i`` per output.",
    )
    degree = _squeezed("degree", "``r`` (one output) or the degrees (several).")
    order = _squeezed("order", "The order (one output) or the orders (several).")
    lambdas = _squeezed("lambdas", "The lambdas (one output) or one tuple per output.")
    coefficients = _squeezed(
        "coefficients", "``c_1 .. c_n`` (one output) or one tuple per output."
    )
    reference_symbols = _squeezed(
        "reference_symbols", "``yd0 .. ydr`` (one output) or one tuple per output."
    )
    reference_names = _squeezed(
        "reference_names", "``yd[0] .. yd[r]`` (one output) or one tuple per output."
    )
    error = _squeezed(
        "error", "``h - yd[0]`` (one output) or the column of the errors.", True
    )
    J = _squeezed("J", "``J`` (one output) or the column of the ``J_i``.", True)

    @property
    def decoupling(self):
        """``a(x)`` for one input and one output, else ``A(x)``."""
        A = self.decoupling_matrix
        if self.system.symbolic and A.shape == (1, 1):
            return A[0, 0]
        return A

    @property
    def numeric(self):
        """The model's ``numeric``: its parameter values put into an expression."""
        return self.system.numeric

    def summary_rows(self) -> list[tuple[str, str]]:
        """What ``print(design)`` shows, as (label, value) rows.

        Returns
        -------
        list of (str, str)
            The model, the degrees and orders, the lambdas and coefficients
            of the ZD polynomial, then the structure analysis' rows.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> rows = dict(zd.zd_design(zd.plants.flexible_joint(), 10).summary_rows())
        >>> rows["lambdas"], rows["coefficients"]
        ('10, 10, 10, 10', '40, 600, 4000, 10000')
        """
        system = self.system
        rows = [
            (
                "model",
                f"{system.name} ({system.nstates} states, {system.ninputs} "
                f"input(s), {system.noutputs} output(s))",
            ),
            ("orders", ", ".join(str(o) for o in self.orders)),
            ("lambdas", numbers(self.lambdas)),
            ("coefficients", numbers(self.coefficients)),
        ]
        return rows + structure_rows(self.structure)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(system={self.system.name!r}, "
            f"degrees={self.degrees}, orders={self.orders}, case={self.case})"
        )

    def __str__(self) -> str:
        return summary_text(repr(self), self.summary_rows())

    def _repr_html_(self) -> str:
        return html_table(repr(self), self.summary_rows())

    def integral_terms(self, integrals: Sequence):
        """``c_{r+1} xi_1 + ... + c_{r+m} xi_m`` for a design of order ``r + m``.

        The ZD polynomial of order ``r + m`` applied to the ``m``-th integral
        ``xi_m`` of the error reads ``a(x) u + J + c_{r+1} xi_1 + ... +
        c_{r+m} xi_m = 0``, where ``xi_j`` is the ``j``-th integral of ``e``.

        Parameters
        ----------
        integrals : sequence of sympy.Expr
            ``xi_1 .. xi_m`` (``m = order - degree`` of them); for ``p > 1``
            one such sequence per output.

        Returns
        -------
        sympy.Expr or sympy.Matrix
            The sum; the column of the sums for ``p > 1``.

        Raises
        ------
        DesignError
            If a count differs from ``order - degree``.

        Examples
        --------
        >>> import sympy as sp, zdcontrol as zd
        >>> xi = sp.Symbol("xi")
        >>> d = zd.zd_design(zd.plants.flexible_joint(output="nonlinear"), 1, order=3)
        >>> d.coefficients, d.integral_terms([xi])
        ((3.0, 3.0, 1.0), 1.0*xi)
        """
        groups = [integrals] if len(self.outputs) == 1 else list(integrals)
        if len(groups) != len(self.outputs):
            raise DesignError(
                f"integral_terms needs one sequence of integrals per output "
                f"({len(self.outputs)}), got {len(groups)}"
            )
        sums = []
        for o, group in zip(self.outputs, groups, strict=True):
            extra = o.order - o.degree
            if len(group) != extra:
                raise DesignError(
                    f"a design of order {o.order} on relative degree {o.degree} "
                    f"needs {extra} integral(s) of the error, got {len(group)}"
                )
            sums.append(sp.S.Zero + integral_sum(o, group))
        return _squeeze(tuple(sums), matrix=True)


def _orders(order, degrees: tuple) -> tuple:
    if order is None:
        return degrees
    if isinstance(order, Sequence | np.ndarray):
        values = list(order)
    elif len(degrees) == 1:
        values = [order]
    else:
        raise DesignError(
            f"order= for several outputs: give one order per output (each at least "
            f"its relative degree, {list(degrees)}), got {order!r}"
        )
    if len(values) != len(degrees):
        raise DesignError(
            f"got {len(values)} order(s) for {len(degrees)} outputs: give one per "
            "output"
        )
    orders = tuple(check_int(v, "order") for v in values)
    for n, r in zip(orders, degrees, strict=True):
        if n < r:
            raise DesignError(
                f"order = {n} is below the relative degree {r}: the ZD polynomial "
                f"needs order >= {r} (order = {r} + m adds m integrals of the error)"
            )
    return orders


def zd_design(system, lambdas, *, order=None) -> ZDDesign:
    """Derive the ZD ingredients ``A(x)`` and ``J(x, t)`` of a model.

    One function for any number of outputs ``p`` and inputs ``m >= p``; with
    one output and one input, ``A`` is the scalar ``a(x) = L_G L_f^{r-1}
    h``.

    Parameters
    ----------
    system : Model
        The model (:class:`~zdcontrol.AffineSystem` or a numeric model).
    lambdas : float or sequence
        ZD design parameters: one number for every order of every output; for
        one output one value per order of its ZD polynomial; for ``p``
        outputs one item per output (a number, repeated, or a sequence).
    order : int or sequence of int, optional
        Order of the ZD polynomial, at least the relative degree ``r``
        (default ``r``); one per output for ``p > 1``. A variant that adds
        ``m`` integrals of the error as controller states
        (integral-enhanced ZD) asks for ``order = r + m`` and ``r + m``
        lambdas; ``J`` keeps ``c_1 .. c_r`` and :meth:`ZDDesign.integral_terms`
        gives the rest.

    Returns
    -------
    ZDDesign

    Raises
    ------
    ArgumentTypeError
        If ``system`` is not a model, or ``lambdas`` or ``order`` has the
        wrong type (a string, a bool).
    DesignError
        If the lambdas are invalid, ``order`` is below the relative degree,
        or the model has fewer inputs than outputs.
    RelativeDegreeError
        If an output has no relative degree.

    Warns
    -----
    ZeroDynamicsWarning
        If the zero dynamics at the origin are unstable.

    See Also
    --------
    vector_relative_degree : The structure the design rests on.

    Examples
    --------
    The nonlinear output ``y2 = x1^2 + x3^2`` has relative degree 2, Case II;
    the coefficients are those of ``(s + 5)^2``:

    >>> from zdcontrol.plants import flexible_joint
    >>> design = zd_design(flexible_joint(output="nonlinear"), 5)
    >>> design.degree, design.case, design.coefficients
    (2, 2, (10.0, 25.0))
    >>> design.decoupling
    2*K_g*K_m*(x1 - x3)/(J_h*R_m)
    >>> zd_design(flexible_joint(), [1.0, 2.0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.DesignError: got 2 lambda(s) but ...

    Three lambdas on relative degree 2, for a law with one integral state:

    >>> zd_design(flexible_joint(output="nonlinear"), [1, 2, 3], order=3).order
    3
    """
    if not is_model(system):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    vrd = vector_relative_degree(system)
    degrees = vrd.degrees
    if sum(degrees) < system.nstates:
        warn_zero_dynamics(system, stacklevel=3)
    orders = _orders(order, degrees)
    lams = check_lambdas(lambdas, orders)
    symbols = reference_symbols(list(degrees))
    names = reference_names(list(degrees))
    partial = [
        OutputDesign(
            system.output_names[i],
            r,
            n,
            lam,
            zd_coefficients(lam),
            symbols[i],
            tuple(names[i]),
            None,
            None,
        )
        for i, (r, n, lam) in enumerate(zip(degrees, orders, lams, strict=True))
    ]
    if system.symbolic:
        terms = model_terms(system, degrees, symbols, vrd.decoupling)
        Js = residual(partial, terms)
        partial = [
            replace(o, error=h - yd[0], J=J)
            for o, h, yd, J in zip(partial, terms.outputs, symbols, Js, strict=True)
        ]
        A = sp.ImmutableMatrix(vrd.decoupling)
    else:
        A = vrd.decoupling
    return ZDDesign(
        system=system,
        outputs=tuple(partial),
        decoupling_matrix=A,
        case=vrd.case,
        structure=vrd,
    )


#: The record of a design with several outputs: the same class.
MIMODesign = ZDDesign

#: Several outputs: the same function.
mimo_design = zd_design
