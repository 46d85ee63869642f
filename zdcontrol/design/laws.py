"""The ZD-type laws, written once over the design terms and an algebra.

Each law is a function ``law(design, terms, algebra, **options) ->
LawValue``: the command ``u`` (``m`` entries), the derivatives of the law's
own states, and what a static law divides by (its guard). ``terms`` are the
:class:`~zdcontrol.design.terms.Terms` of a design (sympy expressions of a
symbolic model, or numbers of a numeric model at one state) and ``algebra``
an :class:`~zdcontrol.model.algebra.Algebra` (exact sympy, or numpy). With
``J`` the column of the ``J_i`` (:func:`~zdcontrol.design.terms.residual`)
and ``A`` the decoupling matrix:

- ZD (eq. 14): ``u = -A^{-1} J`` (minimum norm for ``m > p``; ``-J / a``
  for one input and one output); with an activation of the last error stage
  or integrals of the error (:func:`zd_law`);
- ZGD (eq. 16) and GD: ``du/dt = -eta A^T (A u + J)``, GD with the path's
  derivatives left out of ``J`` (:func:`gradient_law`);
- ZG: ZD away from where ``A`` loses rank, ZGD near it, blended
  (:func:`zg_law`);
- regularized ZD: ``u = -A^T (A A^T + epsilon I)^{-1} J``
  (:func:`regularized_law`).

A :class:`Law` names a law with its options and the limits of its guard; a
controller block evaluates it with the sympy algebra once (symbolic model)
or with the numpy algebra at every call (numeric model).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import sympy as sp

from .terms import Terms, error_stages_of, integral_sum, residual

__all__ = [
    "Law",
    "LawValue",
    "gradient_law",
    "regularized_law",
    "smooth_weight",
    "zd_law",
    "zg_law",
]


@dataclass(frozen=True)
class LawValue:
    """What a law gives at one evaluation (in the algebra it was given).

    Attributes
    ----------
    command : tuple
        ``u``, one entry per input.
    dynamics : tuple
        The derivatives of the law's own states, in the order of
        ``terms.states``.
    divisor : object, optional
        What a static law divides by (``det A``, ...); None when it does not.
    numerators : tuple
        ``divisor * u``, one per input (empty without a divisor).
    """

    command: tuple
    dynamics: tuple
    divisor: Any = None
    numerators: tuple = ()


@dataclass(frozen=True)
class Law:
    """A ZD-type law with its options and the limits of its guard.

    A frozen record: the parameters below are its fields.

    Parameters
    ----------
    function : callable
        ``function(design, terms, algebra, **options) -> LawValue``, a
        module-level function (so that a block pickles).
    options : tuple of (str, object)
        Its keyword options.
    guard : bool, default False
        Whether the block watches the law's divisor (a law that divides).
    tol, umax : float or None
        The guard's tolerance on ``|divisor|`` and largest admissible
        ``|u_j|``; None derives them from the design's scale (see
        :mod:`zdcontrol.blocks.guards`).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> law = zd.zd_controller(zd.plants.flexible_joint(), 10).design.program
    >>> law.function.__name__, law.options, law.guard
    ('zd_law', (('activation', None), ('integral', False)), True)
    """

    function: Callable
    options: tuple = ()
    guard: bool = False
    tol: float | None = None
    umax: float | None = None

    def __call__(self, design, terms: Terms, algebra) -> LawValue:
        """Evaluate the law.

        Parameters
        ----------
        design : ZDDesign
        terms : Terms
        algebra : Algebra

        Returns
        -------
        LawValue
        """
        return self.function(design, terms, algebra, **dict(self.options))


def zd_law(design, terms: Terms, algebra, *, activation=None, integral=False):
    """The ZD law, with an activated last stage and/or integral states.

    With ``N_i = J_i + c_{r+1} xi_i - lambda_n e_n + lambda_n phi(e_n)`` (the
    integral term with ``integral``, the last two with an ``activation``
    ``phi`` of the last error stage ``e_n`` of
    :func:`~zdcontrol.design.terms.error_stages_of`), ``u = A^{-1}(-N)`` and
    ``dxi_i/dt = e_i``.

    Parameters
    ----------
    design : ZDDesign
    terms : Terms
        Its ``states`` are the integrals ``xi_i`` (one per output) with
        ``integral``, else empty.
    algebra : Algebra
    activation : Activation, optional
        A non-linear activation of the last stage.
    integral : bool, default False
        One integral of the error per output (order ``r_i + 1``).

    Returns
    -------
    LawValue
        With the divisor of ``A^{-1}`` and the numerators of ``u``.
    """
    numerators = []
    xis = terms.states if integral else ()
    Js = residual(design.outputs, terms)
    for i, (o, J) in enumerate(zip(design.outputs, Js, strict=True)):
        integrals = [xis[i]] if integral else []
        N = J + integral_sum(o, integrals)
        if activation is not None:
            chain, refs, e = terms.chains[i], terms.references[i], terms.errors[i]
            last = error_stages_of(o, chain, refs, e, integrals)[-1]
            lam = o.lambdas[-1]
            N = N - lam * last + lam * algebra.apply(activation, last)
        numerators.append(N)
    command, parts, divisor = algebra.command_parts(terms.A, algebra.column(numerators))
    return LawValue(
        command=tuple(algebra.entries(command)),
        dynamics=terms.errors if integral else (),
        divisor=divisor,
        numerators=tuple(algebra.entries(parts)),
    )


def _gradient(terms: Terms, algebra, eta, u, J):
    """``-eta A^T (A u + J)``, the ZGD gradient dynamics."""
    A = terms.A
    return -eta * algebra.transpose_times(A, algebra.times(A, u) + J)


def gradient_law(design, terms: Terms, algebra, *, eta, gd=False, integral=False):
    """ZGD ``du/dt = -eta A^T (A u + J)``; GD without the path's derivatives.

    Parameters
    ----------
    design : ZDDesign
    terms : Terms
        Its ``states`` are ``u`` (one per input), then with ``integral`` the
        integrals ``xi_i`` (one per output).
    algebra : Algebra
    eta : float
        The gradient gain.
    gd : bool, default False
        Leave ``yd^{(k)}, k >= 1`` out of ``J`` (the GD law).
    integral : bool, default False
        Add ``c_{r+1} xi_i`` to ``J_i`` and ``dxi_i/dt = e_i``.

    Returns
    -------
    LawValue
    """
    m = len(terms.states) - (len(design.outputs) if integral else 0)
    u, xis = terms.states[:m], terms.states[m:]
    view = terms.without_path_derivatives() if gd else terms
    Js = residual(design.outputs, view)
    if integral:
        Js = [
            J + integral_sum(o, [xi])
            for o, J, xi in zip(design.outputs, Js, xis, strict=True)
        ]
    state = algebra.column(u)
    du = _gradient(terms, algebra, eta, state, algebra.column(Js))
    return LawValue(
        command=tuple(algebra.entries(algebra.command(terms.A, state))),
        dynamics=(*algebra.entries(du), *(terms.errors if integral else ())),
    )


def smooth_weight(s: sp.Expr) -> sp.Expr:
    """The C1 blend ``w(s)`` of the ZG law: 0 below 1/4, 1 above 1.

    ``w = 3 tau^2 - 2 tau^3`` with ``tau = (s - 1/4) / (3/4)`` in between, so
    ``w`` and ``dw/ds`` are continuous.

    Parameters
    ----------
    s : sympy.Expr
        ``a^2 / delta^2`` (``det(A A^T) / delta^{2p}`` for ``p`` outputs).

    Returns
    -------
    sympy.Expr
        A :class:`sympy.Piecewise` of polynomials.

    Examples
    --------
    >>> import sympy as sp
    >>> s = sp.Symbol("s")
    >>> quarter, mid = sp.Rational(1, 4), sp.Rational(5, 8)
    >>> [smooth_weight(s).subs(s, v) for v in (0, quarter, mid, 1, 2)]
    [0, 0, 1/2, 1, 1]
    """
    tau = (s - sp.Rational(1, 4)) * sp.Rational(4, 3)
    return sp.Piecewise(
        (sp.S.Zero, s <= sp.Rational(1, 4)),
        (3 * tau**2 - 2 * tau**3, s < 1),
        (sp.S.One, True),
    )


def zg_law(design, terms: Terms, algebra, *, eta, delta):
    """ZG: ``u = w ZD_damped + (1 - w) v``, ``dv/dt = -eta A^T (A v + J)``.

    ``w = smooth_weight(det(A A^T) / delta^{2p})`` (``a^2 / delta^2`` for one
    output and one input) and ``ZD_damped = -A^T (A A^T + (1 - w) delta^2
    I)^{-1} J``: the ZD law where ``w = 1``, the ZGD state ``v`` where ``w =
    0``.

    Parameters
    ----------
    design : ZDDesign
    terms : Terms
        Its ``states`` are ``v`` (one per input).
    algebra : Algebra
    eta : float
        The gradient gain.
    delta : float
        The threshold.

    Returns
    -------
    LawValue
    """
    A = terms.A
    J = algebra.column(residual(design.outputs, terms))
    v = algebra.column(terms.states)
    d2 = algebra.number(delta) ** 2
    w = algebra.apply(smooth_weight, algebra.gram_det(A) / d2 ** len(design.outputs))
    u = w * algebra.damped_solve(A, -J, (1 - w) * d2) + (1 - w) * v
    return LawValue(
        command=tuple(algebra.entries(algebra.command(A, u))),
        dynamics=tuple(algebra.entries(_gradient(terms, algebra, eta, v, J))),
    )


def regularized_law(design, terms: Terms, algebra, *, epsilon):
    """The damped least-squares ZD law ``u = -A^T (A A^T + epsilon I)^{-1} J``.

    Parameters
    ----------
    design : ZDDesign
    terms : Terms
    algebra : Algebra
    epsilon : float
        The damping.

    Returns
    -------
    LawValue
    """
    J = algebra.column(residual(design.outputs, terms))
    u = -algebra.damped_solve(terms.A, J, algebra.number(epsilon))
    return LawValue(
        command=tuple(algebra.entries(algebra.command(terms.A, u))), dynamics=()
    )
