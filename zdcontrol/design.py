"""The ZD design: what Theorem 1 of the paper derives from a SISO model.

With the relative degree ``r``, ``a(x) = L_G L_f^{r-1} h`` and the
coefficients ``c_k`` of eq. (5), the ZD error equation ``e^{(r)} + c_1
e^{(r-1)} + ... + c_r e = 0`` reads ``a(x) u + J(x, t) = 0`` (eq. 15) with::

    J(x, t) = L_f^r h + sum_k c_k L_f^{r-k} h - (yd^{(r)} + sum_k c_k yd^{(r-k)})

:func:`zd_design` derives these ingredients once; every ZD-type law (ZD,
ZGD, GD and the variants a user writes) is built from them with
:func:`~zdcontrol.controller_block`.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .affine import AffineSystem, require_siso
from .exceptions import ArgumentTypeError, DesignError
from .lie import zd_coefficients
from .reference import reference_symbols
from .validation import check_int

__all__ = ["ZDDesign", "check_lambdas", "zd_design"]


def check_lambdas(lambdas, count: int) -> tuple[float, ...]:
    """Check ZD design parameters and return them as a tuple of floats.

    Parameters
    ----------
    lambdas : real number or sequence of real numbers
        One value per order of the ZD polynomial, or one number repeated
        ``count`` times. Python and numpy numbers are accepted; strings,
        bools and complex numbers are not.
    count : int
        The order of the ZD polynomial (the number of lambdas needed).

    Returns
    -------
    tuple of float

    Raises
    ------
    ArgumentTypeError
        If ``lambdas`` is not a real number or a flat sequence of them.
    DesignError
        On a wrong count or a value that is not finite and > 0.

    Examples
    --------
    >>> import numpy as np
    >>> check_lambdas(np.int64(5), 2)
    (5.0, 5.0)
    >>> check_lambdas("55", 2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentTypeError: lambdas must be ... got str '55'; ...
    """
    if isinstance(lambdas, np.ndarray) and lambdas.ndim == 0:
        lambdas = lambdas[()]
    if isinstance(lambdas, str | bytes):
        raise ArgumentTypeError(
            f"lambdas must be a positive number or a sequence of them, got "
            f"{type(lambdas).__name__} {lambdas!r}; write 5 or (5, 5), not a string"
        )
    if _is_real(lambdas):
        values = [lambdas] * count
    elif isinstance(lambdas, Sequence | np.ndarray):
        values = list(lambdas)
    else:
        raise ArgumentTypeError(
            f"lambdas must be a positive number or a sequence of them, got "
            f"{type(lambdas).__name__} {lambdas!r}"
        )
    for v in values:
        if not _is_real(v):
            raise ArgumentTypeError(
                f"every lambda must be a real number, got {type(v).__name__} {v!r} "
                f"in {lambdas!r}"
            )
    if len(values) != count:
        raise DesignError(
            f"got {len(values)} lambda(s) but the ZD polynomial has order {count}: "
            f"give exactly {count} lambdas (or one number, repeated)"
        )
    lams = tuple(float(v) for v in values)
    bad = [v for v in lams if not (np.isfinite(v) and v > 0)]
    if bad:
        raise DesignError(
            f"every lambda must be finite and > 0 (they are minus the closed-loop "
            f"error poles); got {bad}"
        )
    return lams


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


@dataclass(frozen=True)
class ZDDesign:
    """The symbolic ingredients shared by the ZD-type laws.

    Build it with :func:`zd_design`. Each parameter is kept as the attribute
    of the same name.

    Parameters
    ----------
    system : AffineSystem
        The model the controller is designed on.
    degree : int
        Relative degree ``r``.
    lambdas : tuple of float
        The ZD design parameters, one per order of the ZD polynomial.
    coefficients : tuple of float
        ``c_1 .. c_order`` of eq. (5) (elementary symmetric polynomials of
        the lambdas).
    decoupling : sympy.Expr
        ``a(x) = L_G L_f^{r-1} h`` (symbolic parameters).
    J : sympy.Expr
        ``J(x, t)`` of eq. (15) (symbolic parameters), in the states and the
        reference symbols ``yd[0] .. yd[r]``, with ``c_1 .. c_r``.
    reference_symbols : tuple of sympy.Symbol
        ``yd[0] .. yd[r]``.
    case : int or None
        1, 2 or None when undecided (see :class:`~zdcontrol.RelativeDegree`).
    order : int
        Order of the ZD polynomial, ``len(lambdas) >= degree``. When it is
        ``r + m``, the coefficients ``c_{r+1} .. c_{r+m}`` multiply the first
        to ``m``-th time integrals of the error (see :meth:`integral_terms`).
    error : sympy.Expr
        The tracking error ``e = h(x) - yd[0]`` (symbolic parameters).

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
    """

    system: AffineSystem
    degree: int
    lambdas: tuple
    coefficients: tuple
    decoupling: sp.Expr
    J: sp.Expr
    reference_symbols: tuple
    case: int | None
    order: int
    error: sp.Expr

    def numeric(self, expr) -> sp.Expr:
        """Substitute the model's parameter values into an expression.

        Parameters
        ----------
        expr : sympy.Expr

        Returns
        -------
        sympy.Expr
        """
        return self.system.numeric(expr)

    def integral_terms(self, integrals: Sequence[sp.Expr]) -> sp.Expr:
        """``c_{r+1} xi_1 + ... + c_{r+m} xi_m`` for a design of order ``r + m``.

        The ZD polynomial of order ``r + m`` applied to the ``m``-th integral
        ``xi_m`` of the error reads ``a(x) u + J + c_{r+1} xi_1 + ... +
        c_{r+m} xi_m = 0``, where ``xi_j`` is the ``j``-th integral of ``e``.

        Parameters
        ----------
        integrals : sequence of sympy.Expr
            ``xi_1 .. xi_m`` (``m = order - degree`` of them).

        Returns
        -------
        sympy.Expr

        Raises
        ------
        DesignError
            If the count differs from ``order - degree``.

        Examples
        --------
        >>> import sympy as sp, zdcontrol as zd
        >>> xi = sp.Symbol("xi")
        >>> d = zd.zd_design(zd.plants.flexible_joint(output="nonlinear"), 1, order=3)
        >>> d.coefficients, d.integral_terms([xi])
        ((3.0, 3.0, 1.0), 1.0*xi)
        """
        extra = self.order - self.degree
        if len(integrals) != extra:
            raise DesignError(
                f"a design of order {self.order} on relative degree {self.degree} "
                f"needs {extra} integral(s) of the error, got {len(integrals)}"
            )
        return sp.Add(
            *(
                c * xi
                for c, xi in zip(
                    self.coefficients[self.degree :], integrals, strict=True
                )
            )
        )


def zd_design(system: AffineSystem, lambdas, *, order: int | None = None) -> ZDDesign:
    """Derive the ZD ingredients ``a(x)`` and ``J(x, t)`` for a SISO system.

    Parameters
    ----------
    system : AffineSystem
        A single-input single-output model.
    lambdas : float or sequence of float
        ZD design parameters; one per order of the ZD polynomial, or a single
        number to repeat.
    order : int, optional
        Order of the ZD polynomial, at least the relative degree ``r``
        (default ``r``). A variant that adds ``m`` integrals of the error as
        controller states (integral-enhanced ZD) asks for ``order = r + m``
        and ``r + m`` lambdas; ``J`` keeps ``c_1 .. c_r`` and
        :meth:`ZDDesign.integral_terms` gives the rest.

    Returns
    -------
    ZDDesign

    Raises
    ------
    ArgumentTypeError
        If ``lambdas`` or ``order`` has the wrong type (a string, a bool).
    DesignError
        If the system has more than one input, the lambdas are invalid or
        ``order`` is below the relative degree.
    RelativeDegreeError
        If the system has no relative degree.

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
    if not isinstance(system, AffineSystem):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    require_siso(system, "a ZD design")
    rd = system.relative_degree()
    if rd.degree < system.nstates:
        from .mimo import warn_zero_dynamics

        warn_zero_dynamics(system, stacklevel=3)
    r = rd.degree
    n = r if order is None else check_int(order, "order")
    if n < r:
        raise DesignError(
            f"order = {n} is below the relative degree {r}: the ZD polynomial needs "
            f"order >= {r} (order = {r} + m adds m integrals of the error)"
        )
    lams = check_lambdas(lambdas, n)
    c = zd_coefficients(lams)
    yd = reference_symbols(r)
    plant_part = system.lie_f(r) + sum(
        ck * system.lie_f(r - k) for k, ck in enumerate(c[:r], start=1)
    )
    ref_part = yd[r] + sum(ck * yd[r - k] for k, ck in enumerate(c[:r], start=1))
    return ZDDesign(
        system=system,
        degree=r,
        lambdas=lams,
        coefficients=c,
        decoupling=rd.decoupling,
        J=plant_part - ref_part,
        reference_symbols=yd,
        case=rd.case,
        order=n,
        error=system.h - yd[0],
    )
