"""Activation functions of the last ZD stage, and the finite-time bound.

A ZD design of order ``n`` factors the error polynomial into first-order
stages (see :func:`~zdcontrol.blocks.robust.error_stages`)::

    e_1 = z,   e_{k+1} = de_k/dt + lambda_k e_k   (k = 1 .. n-1)

and the linear ZD law imposes ``de_n/dt = -lambda_n e_n``. The robust family
replaces the last stage by ``de_n/dt = -lambda_n phi(e_n)`` with an
activation ``phi`` from the registry below (Zhang's "activation functions";
Li, Chen, Liu 2013 for sign-bi-power). Each ``phi`` is strictly increasing
with ``phi(0) = 0``, so ``V = e_n^2 / 2`` has ``dV/dt = -lambda_n e_n
phi(e_n) < 0`` for ``e_n != 0``: ``e_n -> 0``, and the earlier (linear,
stable) stages then bring ``e`` to zero.

=================  ==========================================  ===================
name               ``phi(e)``                                  ``p`` (default)
=================  ==========================================  ===================
``linear``         ``e``                                       none
``power-sigmoid``  ``e^p`` for ``|e| >= 1``, else              odd integer >= 3
                   ``tanh(xi e / 2) / tanh(xi / 2)``, xi = 4   (3)
``sinh``           ``sinh(p e)``                               gain > 0 (1)
``sign-bi-power``  ``(sgn(e)|e|^p + sgn(e)|e|^(1/p)) / 2``     in (0, 1) (3/4)
=================  ==========================================  ===================

A callable ``phi(e) -> sympy.Expr`` adds a user activation (checked: real,
finite, ``phi(0) = 0`` and strictly increasing on ``[-5, 5]``).

**Finite time (sign-bi-power).** With ``w = |e_n|``, ``dw/dt = -lambda (w^p +
w^(1/p)) / 2``, so ``e_n`` reaches zero exactly at (:func:`settling_time`)::

    t_f = (2 / lambda) int_0^{w_0} dw / (w^p + w^(1/p))

Dropping ``w^(1/p)`` gives ``t_f <= 2 w_0^(1-p) / (lambda (1-p))``. For
``w_0 > 1`` splitting the integral at ``w = 1`` (``w^p`` below, ``w^(1/p)``
above) gives the tighter ``t_f <= 2 (1 + p - p w_0^((p-1)/p)) / (lambda
(1-p))``, which stays below ``2 (1 + p) / (lambda (1-p))`` for every
``w_0``: :func:`finite_time_bound` returns the smaller of the two.

**Solver settings.** ``phi`` is continuous but not Lipschitz at 0, so after
the finite-time hit a solver keeps ``e_n`` at zero only to its tolerance and
its step size shrinks like ``atol^(1-p)``. With ``p >= 0.7`` the default
LSODA (compiled backends) integrates the flexible-joint loop in under a
second (20 s horizon); ``p = 1/2`` costs ten times more there and a minute
per simulated 2 s on the python-control backend, hence the default ``p =
3/4``. On small loops ``method="BDF"`` (implicit: its backward step on
``-k sgn(e)|e|^p`` cannot overshoot zero) is clean for every ``p``;
``method="Radau"`` does not finish.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import sympy as sp
from scipy.integrate import quad

from ..base.validation import check_choice, check_int, check_real
from ..exceptions import ArgumentError, ArgumentTypeError, ExpressionError
from ..symbolic.names import lambdify
from ..symbolic.parsing import check_expression

__all__ = [
    "ACTIVATIONS",
    "Activation",
    "ActivationName",
    "activation",
    "finite_time_bound",
    "settling_time",
]

ActivationName = Literal["linear", "power-sigmoid", "sinh", "sign-bi-power"]


#: The registry: activation name -> one line describing ``phi``.
ACTIVATIONS: dict[str, str] = {
    "linear": "phi(e) = e (the ZD law of the paper)",
    "power-sigmoid": "e^p for |e| >= 1, tanh(2 e)/tanh(2) otherwise (p odd >= 3)",
    "sinh": "phi(e) = sinh(p e) (p > 0)",
    "sign-bi-power": "(sgn(e)|e|^p + sgn(e)|e|^(1/p))/2, finite time (0 < p < 1)",
}


#: The sigmoid's steepness ``xi`` in power-sigmoid (Zhang's usual choice).
SIGMOID_XI = 4


#: The symbol the activations are written in.
E = sp.Symbol("e", real=True)


#: Where a user activation is checked to be finite, zero at 0 and increasing.
_GRID = np.linspace(-5.0, 5.0, 201)


@dataclass(frozen=True)
class Activation:
    """An activation ``phi`` of the last ZD stage.

    Build it with :func:`activation`.

    Parameters
    ----------
    name : str
        Registry name, or ``"custom"`` for a callable.
    phi : sympy.Expr
        ``phi`` in the real symbol :data:`E` (``e``).
    p : float or None
        The shape parameter used (None for linear and custom).

    Examples
    --------
    >>> act = activation("sign-bi-power", p=0.5)
    >>> act.phi
    e**2*sign(e)/2 + sqrt(Abs(e))*sign(e)/2
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> float(act(x).subs(x, 4))
    9.0
    """

    name: str
    phi: sp.Expr
    p: float | None

    def __call__(self, expr: sp.Expr) -> sp.Expr:
        """``phi(expr)``."""
        return self.phi.xreplace({E: expr})

    @property
    def linear(self) -> bool:
        """Whether ``phi(e) = e``."""
        return self.phi == E


def _power_sigmoid(p: float) -> sp.Expr:
    xi = sp.Integer(SIGMOID_XI)
    sigmoid = sp.tanh(xi * E / 2) / sp.tanh(xi / 2)
    return sp.Piecewise((E ** sp.Integer(int(p)), sp.Abs(E) >= 1), (sigmoid, True))


def _sign_bi_power(p: float) -> sp.Expr:
    # an exact rational exponent (0.5 -> 1/2) keeps the law readable
    q = sp.Rational(repr(p))
    return (sp.sign(E) * sp.Abs(E) ** q + sp.sign(E) * sp.Abs(E) ** (1 / q)) / 2


def _check_p(name: str, p) -> float:
    if name == "power-sigmoid":
        power = check_int(3 if p is None else p, "p (the power of power-sigmoid)")
        if power < 3 or power % 2 == 0:
            raise ArgumentError(
                f"power-sigmoid needs an odd integer p >= 3 (so phi stays odd and "
                f"increasing), got p={power}"
            )
        return float(power)
    if name == "sinh":
        return check_real(
            1.0 if p is None else p, "p (the gain of sinh)", low=0, low_open=True
        )
    value = 0.75 if p is None else p
    try:
        return check_real(value, "p", low=0, high=1, low_open=True, high_open=True)
    except ArgumentError as exc:
        raise ArgumentError(
            f"sign-bi-power needs 0 < p < 1 (p = 1 is the linear law, p outside "
            f"(0, 1) loses finite-time convergence), got p={value!r}"
        ) from exc


def activation(
    kind: ActivationName | Callable[[sp.Symbol], sp.Expr] = "linear",
    p: float | None = None,
) -> Activation:
    """Look up an activation of the last ZD stage, or check a user one.

    Parameters
    ----------
    kind : {"linear", "power-sigmoid", "sinh", "sign-bi-power"} or callable
        A registry name (see :data:`ACTIVATIONS`), or a callable taking the
        real sympy symbol ``e`` and returning a sympy expression in it
        (sympy functions such as ``sp.tanh``, not numpy ones).
    p : float, optional
        The activation's shape parameter: the odd power of power-sigmoid
        (default 3), the gain of sinh (default 1), the exponent of
        sign-bi-power in (0, 1) (default 3/4). Not accepted for linear or a
        callable.

    Returns
    -------
    Activation

    Raises
    ------
    ArgumentError
        For an unknown name, a ``p`` out of range or given where it does not
        apply, or a callable whose ``phi(0) != 0`` or that is not strictly
        increasing.
    ArgumentTypeError
        For a ``kind`` that is neither a string nor a callable, a ``p`` of
        the wrong type, or a callable that fails on a sympy symbol or
        returns something other than a sympy expression.
    ExpressionError
        If the callable's expression uses other symbols, is complex or not
        finite.

    Examples
    --------
    >>> activation("power-sigmoid").phi
    Piecewise((e**3, Abs(e) >= 1), (tanh(2*e)/tanh(2), True))
    >>> import sympy as sp
    >>> activation(lambda e: sp.atan(e)).phi
    atan(e)
    >>> activation("sign-bi-power", p=2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: sign-bi-power needs 0 < p < 1 ...
    """
    if callable(kind):
        if p is not None:
            raise ArgumentError(
                f"p={p!r} applies to the registry activations only; put the "
                "parameter inside your callable"
            )
        return Activation("custom", _user_phi(kind), None)
    if not isinstance(kind, str):
        raise ArgumentTypeError(
            f"activation must be one of {list(ACTIVATIONS)} or a callable, got "
            f"{type(kind).__name__} {kind!r}"
        )
    name = check_choice(kind, "activation", ACTIVATIONS)
    if name == "linear":
        if p is not None:
            raise ArgumentError(
                f"the linear activation takes no p, got p={p!r}; leave p out or "
                "choose activation='sign-bi-power', 'power-sigmoid' or 'sinh'"
            )
        return Activation(name, E, None)
    value = _check_p(name, p)
    if name == "power-sigmoid":
        phi = _power_sigmoid(value)
    elif name == "sinh":
        phi = sp.sinh(sp.Float(value) * E)
    else:
        phi = _sign_bi_power(value)
    return Activation(name, phi, value)


def _user_phi(fn: Callable) -> sp.Expr:
    try:
        out = fn(E)
    except Exception as exc:
        raise ArgumentTypeError(
            f"the activation callable failed on the sympy symbol e "
            f"({type(exc).__name__}: {exc}); write it with sympy functions "
            "(sp.tanh, sp.Abs), not numpy"
        ) from exc
    if isinstance(out, bool) or not isinstance(out, sp.Expr | int | float):
        raise ArgumentTypeError(
            f"the activation callable must return a sympy expression in e, got "
            f"{type(out).__name__} {out!r}"
        )
    phi = check_expression(out, "the activation")
    stray = sorted(map(str, phi.free_symbols - {E}))
    if stray:
        raise ExpressionError(
            f"the activation {phi} uses {stray}; it may use only its argument e "
            "(put numbers in place of parameters)"
        )
    if E not in phi.free_symbols:
        raise ArgumentError(
            f"the activation {phi} does not depend on e; it must be strictly "
            "increasing with phi(0) = 0"
        )
    with np.errstate(all="ignore"):
        values = np.asarray(
            lambdify(E, phi, "numpy")(_GRID) * np.ones_like(_GRID), dtype=complex
        )
    if not np.all(np.isfinite(values)) or np.any(np.abs(values.imag) > 0):
        raise ExpressionError(f"the activation {phi} is not real and finite on [-5, 5]")
    real = values.real
    at0 = real[len(_GRID) // 2]
    if abs(at0) > 1e-12:
        raise ArgumentError(
            f"the activation {phi} has phi(0) = {at0:g}; it must vanish at 0 so "
            "that e = 0 stays the equilibrium"
        )
    if np.any(np.diff(real) <= 0):
        bad = float(_GRID[int(np.argmax(np.diff(real) <= 0))])
        raise ArgumentError(
            f"the activation {phi} is not strictly increasing (near e = {bad:g}); "
            "the last ZD stage converges only for an increasing phi"
        )
    return phi


def settling_time(e0: float, lam: float, p: float) -> float:
    """The exact time at which sign-bi-power brings ``e_n`` to zero.

    ``t_f = (2 / lambda) int_0^{|e0|} dw / (w^p + w^(1/p))`` (module
    docstring), by quadrature.

    Parameters
    ----------
    e0 : float
        ``e_n(0)``.
    lam : float
        ``lambda_n`` > 0.
    p : float
        Exponent in (0, 1).

    Returns
    -------
    float
        ``t_f``, in the time unit of ``1 / lambda``; 0 for ``e0 = 0``.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For values out of range or of the wrong type.

    Examples
    --------
    With ``p = 1/2``, ``|e0| = 1`` and ``lambda = 1`` it lies between the
    bound ``2 / (lambda (1-p)) = 4`` and half of it (for ``w <= 1``,
    ``w^(1/p) <= w^p``):

    >>> t = settling_time(1.0, 1.0, 0.5)
    >>> bool(2.0 < t < finite_time_bound(1.0, 1.0, 0.5) == 4.0)
    True
    """
    w0, lam, p = _check_bound_args(e0, lam, p)
    if w0 == 0:
        return 0.0
    value, _ = quad(lambda w: 1.0 / (w**p + w ** (1 / p)), 0.0, w0, limit=200)
    return 2.0 * value / lam


def finite_time_bound(e0: float, lam: float, p: float) -> float:
    """An upper bound on the time sign-bi-power takes to bring ``e_n`` to zero.

    ``min(2 w0^(1-p) / (lambda (1-p)), 2 (1 + p - p w0^((p-1)/p)) / (lambda
    (1-p)))`` with ``w0 = |e_n(0)|``, the second only for ``w0 > 1`` (see
    the module docstring for the derivation).

    Parameters
    ----------
    e0, lam, p : float
        ``e_n(0)``, ``lambda_n`` and the exponent, checked as by
        :func:`settling_time`.

    Returns
    -------
    float
        The bound, never below ``settling_time(e0, lam, p)``.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        As :func:`settling_time`.

    Examples
    --------
    >>> finite_time_bound(1.0, 10.0, 0.5)
    0.4
    >>> round(finite_time_bound(100.0, 10.0, 0.5), 4)  # below 2 (1 + p)/(lam (1-p))
    0.598
    """
    w0, lam, p = _check_bound_args(e0, lam, p)
    simple = 2.0 * w0 ** (1 - p) / (lam * (1 - p))
    if w0 <= 1:
        return simple
    split = 2.0 * (1 + p - p * w0 ** ((p - 1) / p)) / (lam * (1 - p))
    return min(simple, split)


def _check_bound_args(e0, lam, p) -> tuple[float, float, float]:
    w0 = abs(check_real(e0, "e0"))
    lam = check_real(lam, "lam", low=0, low_open=True)
    p = check_real(p, "p", low=0, high=1, low_open=True, high_open=True)
    return w0, lam, p
