"""The robust ZD family, built from public names with :func:`controller_block`.

Every law here starts from the ZD design of :func:`~zdcontrol.zd_design`:
``a(x) u + J(x, t) = 0`` is the ZD error equation ``P(d/dt) e = 0`` with
``P(s) = prod (s + lambda_i)`` (eq. 15). The variants change one thing each:

- **Activation** (``zd_controller(..., activation=, p=)``): factor ``P`` into
  first-order stages ``e_1 = z``, ``e_{k+1} = de_k/dt + lambda_k e_k``
  (:func:`error_stages`). Then ``P(d/dt) z = de_n/dt + lambda_n e_n``, so
  ``de_n/dt = a u + J - lambda_n e_n`` (with the integral terms when ``z =
  xi``), and imposing ``de_n/dt = -lambda_n phi(e_n)`` on the last stage
  only gives::

      u = -(J - lambda_n e_n + lambda_n phi(e_n)) / a

  ``phi`` itself appears, never its derivative; ``e_n`` is in the states and
  the reference (``e^{(j)} = L_f^j h - yd^{(j)}`` for ``j < r``). With
  ``phi(e) = e`` this is the ZD law ``-J / a``.
- **Integral enhancement** (``zd_controller(..., integral=True)``, after Jin,
  Zhang et al., IEEE TNNLS 2016): the block integrates ``xi = int e`` and
  applies the ZD polynomial of order ``r + 1`` to ``xi``: ``e^{(r)} + c_1
  e^{(r-1)} + ... + c_r e + c_{r+1} xi = 0``, i.e. ``u = -(J + c_{r+1} xi) /
  a``. A disturbance ``d`` at the plant input enters as ``P(d/dt) xi = a d``,
  so ``E(s) = s a D(s) / P(s)``: a constant ``d`` leaves no steady error, a
  ramp ``d = k t`` leaves ``e -> a k / c_{r+1} = a k / prod lambda_i``
  (plain ZD: ``e -> a d / c_r`` for a constant ``d``).
- **ZG switching** (:func:`zg_controller`): ZD while ``|a| >= delta``, the
  ZGD gradient dynamics ``dv/dt = -eta a (a v + J)`` near the DBZ set, with a
  C1 blend in between (no switching event, so nothing to chatter).
- **Regularization** (:func:`regularized_zd_controller`): the damped
  least-squares solution ``u = -a J / (a^2 + epsilon)`` of ``a u + J = 0``,
  finite everywhere.

Integral-enhanced ZGD (:func:`integral_zgd_controller`) combines the
integral state with the ZGD gradient dynamics.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np
import sympy as sp

from ..base.validation import check_real
from ..design import activations
from ..design.activations import ActivationName
from ..design.lambdas import zd_coefficients
from ..design.record import ZDDesign, zd_design
from ..exceptions import ArgumentError, ArgumentTypeError, DBZWarning, DesignError
from ..model.affine import AffineSystem
from ..symbolic.iosys import Guard
from .block import ControllerBlock, controller_block

__all__ = [
    "error_stages",
    "integral_zgd_controller",
    "regularized_zd_controller",
    "zd_variant_controller",
    "zg_controller",
]


def error_stages(design: ZDDesign, integrals: Sequence[sp.Expr] = ()) -> tuple:
    """The first-order stages ``e_1``, ..., ``e_n`` of a ZD design of order ``n``.

    ``e_1 = z`` and ``e_{k+1} = de_k/dt + lambda_k e_k``, where ``z = e`` for
    a design of order ``r`` and ``z = xi_m`` (the ``m``-th integral of ``e``)
    for order ``r + m``. So ``e_k = prod_{i<k} (d/dt + lambda_i) z``, written
    with ``d^j z/dt^j = xi_{m-j}`` for ``j < m`` and ``e^{(j)} = L_f^j h -
    yd^{(j)}`` for ``j < r``: every stage is a function of the states, the
    reference and the integrals, and ``de_n/dt + lambda_n e_n = a u + J +
    c_{r+1} xi_1 + ... + c_{r+m} xi_m``.

    Parameters
    ----------
    design : ZDDesign
        From :func:`~zdcontrol.zd_design`; its lambdas, in order, are
        ``lambda_1 .. lambda_n``.
    integrals : sequence of sympy.Expr, optional
        ``xi_1 .. xi_m`` (``m = design.order - design.degree``).

    Returns
    -------
    tuple of sympy.Expr
        ``(e_1, ..., e_n)`` (symbolic parameters).

    Raises
    ------
    DesignError
        If the number of integrals differs from ``order - degree``.

    Examples
    --------
    The double integrator ``x1' = x2, x2' = u, y = x1`` with ``lambda =
    (2, 3)``: ``e_2 = e' + 2 e = x2 - yd1 + 2 (x1 - yd0)``.

    >>> import sympy as sp, zdcontrol as zd
    >>> x1, x2 = sp.symbols("x1 x2", real=True)
    >>> di = zd.AffineSystem([x1, x2], [x2, 0], [[0], [1]], x1, name="di")
    >>> error_stages(zd.zd_design(di, [2, 3]))
    (x1 - yd0, 2.0*x1 + x2 - 2.0*yd0 - yd1)
    """
    r, n = design.degree, design.order
    m = n - r
    if len(integrals) != m:
        raise DesignError(
            f"a design of order {n} on relative degree {r} has {m} integral(s) "
            f"of the error as its base, got {len(integrals)}"
        )
    system = design.system
    yd = design.reference_symbols
    # d^j z / dt^j for j = 0 .. n-1, with z the innermost integral
    derivs = [*reversed(list(integrals)), *(system.lie_f(j) - yd[j] for j in range(r))]
    stages = []
    for k in range(1, n + 1):
        b = (
            (sp.S.One, *zd_coefficients(design.lambdas[: k - 1]))
            if k > 1
            else (sp.S.One,)
        )
        stages.append(sp.Add(*(bj * derivs[k - 1 - j] for j, bj in enumerate(b))))
    return tuple(stages)


def _positive(value, name: str, meaning: str) -> float:
    try:
        return check_real(value, name, low=0, low_open=True)
    except ArgumentError as exc:
        raise DesignError(
            f"{name} must be finite and > 0 ({meaning}), got {value!r}"
        ) from exc


def _check_name(name) -> str:
    if not isinstance(name, str) or not name:
        raise ArgumentTypeError(f"name must be a non-empty string, got {name!r}")
    return name


def _design(system, lambdas, integral: bool) -> ZDDesign:
    if not isinstance(integral, bool | np.bool_):
        raise ArgumentTypeError(
            f"integral must be True or False, got {type(integral).__name__} "
            f"{integral!r}"
        )
    if not integral:
        return zd_design(system, lambdas)
    if not isinstance(system, AffineSystem):
        return zd_design(system, lambdas)  # raises its ArgumentTypeError
    r = system.relative_degree().degree
    count = None if np.ndim(lambdas) == 0 else len(lambdas)
    if count is not None and count != r + 1:
        raise DesignError(
            f"integral=True needs r + 1 = {r + 1} lambdas (the integral state "
            f"adds one error pole to the {r} of the relative degree), got {count}"
        )
    return zd_design(system, lambdas, order=r + 1)


def _warn_dbz(system: AffineSystem, design: ZDDesign, what: str) -> None:
    if design.case == 2:
        rd = system.relative_degree()
        warnings.warn(
            f"the {what} for {system.name} divides by L_G L_f^{design.degree - 1} "
            f"h = {design.decoupling}, which vanishes on {rd.dbz_set} (the DBZ "
            "problem); a simulation reaching it raises SingularityError. "
            "Consider zg_controller or regularized_zd_controller.",
            DBZWarning,
            stacklevel=4,
        )


def zd_variant_controller(
    system: AffineSystem,
    lambdas,
    *,
    activation: ActivationName | Callable[[sp.Symbol], sp.Expr] = "linear",
    p: float | None = None,
    integral: bool = False,
    name: str = "zd",
    tol: float = 1e-6,
    umax: float = 1e6,
) -> ControllerBlock:
    """The ZD law with an activated last stage and/or an integral state.

    What :func:`~zdcontrol.zd_controller` runs when it is given
    ``activation``, ``p`` or ``integral``. With ``n = r`` (or ``r + 1`` and
    ``z = xi = int e`` when ``integral``) and the stages of
    :func:`error_stages`::

        u = -(J + c_{r+1} xi - lambda_n e_n + lambda_n phi(e_n)) / a
        dxi/dt = e                                  (integral only)

    so that ``de_n/dt = -lambda_n phi(e_n)`` while the stages before it stay
    linear. The lambdas are used in order: ``lambdas[-1]`` is the activated
    stage's ``lambda_n``.

    Parameters
    ----------
    system : AffineSystem
        The design model.
    lambdas : float or sequence of float
        ``r`` values (``r + 1`` with ``integral=True``), or one number.
    activation : str or callable, default "linear"
        See :func:`~zdcontrol.design.activations.activation`.
    p : float, optional
        The activation's shape parameter.
    integral : bool, default False
        Add the integral state ``xi`` (signal name ``xi``, starts at 0).
    name : str, default "zd"
        Block name.
    tol, umax : float
        The guard on ``a(x)`` and on ``|u|``, as :func:`~zdcontrol.zd_controller`.

    Returns
    -------
    ControllerBlock
        ``design.kind`` is ``"zd"`` or ``"izd"`` (integral), followed by
        ``"-<activation>"`` for a non-linear activation; ``design.settings``
        holds ``tol``, ``umax`` and ``p`` when it applies.

    Raises
    ------
    ArgumentError
        For an unknown activation, a bad ``p``, or a NaN/infinite/non-positive
        ``tol``/``umax``.
    ArgumentTypeError
        For arguments of the wrong type (including a non-bool ``integral``).
    DesignError
        For wrong lambdas (with ``integral=True`` there must be ``r + 1``).

    Warns
    -----
    DBZWarning
        For a Case II system.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> izd = zd.zd_controller(plant, 10, integral=True)
    >>> izd.state_labels, izd.design.kind, izd.design.order
    (['xi'], 'izd', 5)
    >>> ft = zd.zd_controller(plant, 10, activation="sign-bi-power", p=0.5)
    >>> ft.design.kind, ft.design.settings["p"]
    ('zd-sign-bi-power', 0.5)
    """
    name = _check_name(name)
    act = activations.activation(activation, p)
    tol = check_real(tol, "tol", low=0, low_open=True)
    umax = check_real(umax, "umax", low=0, low_open=True, allow_inf=True)
    design = _design(system, lambdas, integral)
    _warn_dbz(system, design, "ZD law")
    states: list[sp.Symbol] = []
    if integral:
        states = [sp.Symbol("xi_" + name.replace("-", "_"), real=True)]
    extra = design.integral_terms(states) if states else sp.S.Zero
    numerator = design.J + extra
    if not act.linear:
        last = error_stages(design, states)[-1]
        lam = design.lambdas[-1]
        numerator = numerator - lam * last + lam * act(last)
    settings = {"tol": tol, "umax": umax}
    if act.p is not None:
        settings["p"] = act.p
    kind = ("izd" if integral else "zd") + ("" if act.linear else "-" + act.name)
    guard = Guard(
        design.decoupling, tol, f"L_G L_f^{design.degree - 1} h", numerator, umax
    )
    return controller_block(
        design,
        -numerator / design.decoupling,
        states=states,
        dynamics=[design.error] if integral else [],
        state_names=["xi"] if integral else None,
        guards=[guard],
        kind=kind,
        name=name,
        settings=settings,
    )


def smooth_weight(s: sp.Expr) -> sp.Expr:
    """The C1 blend ``w(s)`` of :func:`zg_controller`: 0 below 1/4, 1 above 1.

    ``w = 3 tau^2 - 2 tau^3`` with ``tau = (s - 1/4) / (3/4)`` in between, so
    ``w`` and ``dw/ds`` are continuous.

    Parameters
    ----------
    s : sympy.Expr
        ``a^2 / delta^2``.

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


def zg_controller(
    system: AffineSystem,
    lambdas,
    eta: float,
    delta: float,
    u0: float = 0.0,
    name: str = "zg",
) -> ControllerBlock:
    """The Zhang-gradient (ZG) switching controller: ZD away from the DBZ set.

    The block integrates the ZGD gradient dynamics (eq. 16, not GD: it keeps
    the path's derivatives) ``dv/dt = -eta a (a v + J)`` all the time, and
    outputs::

        u = w (-J a / (a^2 + (1 - w) delta^2)) + (1 - w) v,
        w = smooth_weight(a^2 / delta^2)

    ``w = 1`` for ``|a| >= delta`` (then ``u = -J / a``, the ZD law exactly),
    ``w = 0`` for ``|a| <= delta / 2`` (then ``u = v``, ZGD), and a C1 blend
    in between. The denominator is at least ``delta^2 / 4`` wherever ``w <
    1`` and ``a^2 >= delta^2`` where ``w = 1``, so the law never divides by
    zero; the output is a continuous function of the state, so there is no
    switching event and nothing can chatter, and the compiled backend fuses
    it. While ``|a| >= delta`` the background state ``v`` converges to the
    ZD law at the rate ``eta a^2 >= eta delta^2``, so the hand-over to ZGD
    is bumpless when ``eta delta^2`` is large against the path's rate.

    Parameters
    ----------
    system : AffineSystem
        The design model.
    lambdas : float or sequence of float
        ZD design parameters (``r`` of them, or one number).
    eta : float
        Gradient gain > 0 (stiff when ``eta a^2`` is large: the compiled
        LSODA handles it).
    delta : float
        Threshold on ``|a(x)|`` > 0.
    u0 : float, default 0.0
        Initial value of ``v``.
    name : str, default "zg"
        Block name.

    Returns
    -------
    ControllerBlock
        State ``v`` (signal name ``v``), output ``u``; ``design.kind`` is
        ``"zg"``, ``design.settings`` is ``{"eta": ..., "delta": ...}``.

    Raises
    ------
    DesignError
        For wrong lambdas, or ``eta``/``delta`` not finite and > 0.
    ArgumentTypeError, ArgumentError
        For values of the wrong type, or a NaN/infinite ``u0``.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> zg = zd.zg_controller(zd.plants.flexible_joint(output="nonlinear"), 5,
    ...                       eta=1e3, delta=0.5)
    >>> zg.state_labels, zg.design.kind, zg.design.settings
    (['v'], 'zg', {'eta': 1000.0, 'delta': 0.5})
    """
    name = _check_name(name)
    eta = _positive(eta, "eta", "the gradient-dynamics gain")
    delta = _positive(delta, "delta", "the threshold on |a(x)| below which ZGD acts")
    u0 = check_real(u0, "u0")
    design = zd_design(system, lambdas)
    a, J = design.decoupling, design.J
    v = sp.Symbol("v_" + name.replace("-", "_"), real=True)
    d2 = sp.Float(delta) ** 2
    w = smooth_weight(a**2 / d2)
    law = w * (-J * a / (a**2 + (1 - w) * d2)) + (1 - w) * v
    return controller_block(
        design,
        law,
        states=[v],
        dynamics=[-eta * a * (a * v + J)],
        state_names=["v"],
        x0={"v": u0},
        kind="zg",
        name=name,
        settings={"eta": eta, "delta": delta},
    )


def regularized_zd_controller(
    system: AffineSystem, lambdas, epsilon: float, name: str = "rzd"
) -> ControllerBlock:
    """The regularized (damped least-squares) ZD law ``u = -a J / (a^2 + epsilon)``.

    It minimizes ``(a u + J)^2 + epsilon u^2`` (Nakamura-Hanafusa / Wampler
    damping), the static counterpart of ZGD's equilibrium: finite on the DBZ
    set (``u = 0`` where ``a = 0``), and the ZD law up to the factor ``a^2 /
    (a^2 + epsilon)`` away from it. It leaves the residual ``a u + J =
    epsilon J / (a^2 + epsilon)`` in the ZD equation, so the tracking error
    grows with ``epsilon / a^2``.

    Parameters
    ----------
    system : AffineSystem
        The design model.
    lambdas : float or sequence of float
        ZD design parameters.
    epsilon : float
        Damping > 0 (in the units of ``a^2``).
    name : str, default "rzd"
        Block name.

    Returns
    -------
    ControllerBlock
        A static block; ``design.kind`` is ``"rzd"``, ``design.settings`` is
        ``{"epsilon": ...}``.

    Raises
    ------
    DesignError
        For wrong lambdas or ``epsilon`` not finite and > 0.
    ArgumentTypeError
        For values of the wrong type.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> rzd = zd.regularized_zd_controller(
    ...     zd.plants.flexible_joint(output="nonlinear"), 5, epsilon=1e-2)
    >>> rzd.state_labels, rzd.design.kind
    ([], 'rzd')
    """
    name = _check_name(name)
    epsilon = _positive(epsilon, "epsilon", "the damping of the least-squares law")
    design = zd_design(system, lambdas)
    a, J = design.decoupling, design.J
    return controller_block(
        design,
        -a * J / (a**2 + sp.Float(epsilon)),
        kind="rzd",
        name=name,
        settings={"epsilon": epsilon},
    )


def integral_zgd_controller(
    system: AffineSystem,
    lambdas,
    eta: float,
    u0: float = 0.0,
    name: str = "izgd",
) -> ControllerBlock:
    """Integral-enhanced ZGD: ZGD on the order ``r + 1`` ZD equation of ``xi``.

    ``du/dt = -eta a (a u + J + c_{r+1} xi)``, ``dxi/dt = e``: the gradient
    dynamics of :func:`~zdcontrol.zgd_controller` on the integral-enhanced
    ZD equation, so it needs no division by ``a`` and rejects constant input
    disturbances like ``zd_controller(..., integral=True)`` (when ``u``
    reaches the ZD solution).

    Parameters
    ----------
    system : AffineSystem
        The design model.
    lambdas : float or sequence of float
        ``r + 1`` ZD design parameters, or one number.
    eta : float
        Gradient gain > 0.
    u0 : float, default 0.0
        Initial control value.
    name : str, default "izgd"
        Block name.

    Returns
    -------
    ControllerBlock
        States ``u`` and ``xi``; output ``u``; ``design.kind`` is ``"izgd"``.

    Raises
    ------
    DesignError
        For wrong lambdas (``r + 1`` of them) or ``eta`` not finite and > 0.
    ArgumentTypeError, ArgumentError
        For values of the wrong type, or a NaN/infinite ``u0``.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> c = zd.integral_zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
    >>> c.state_labels, c.design.order
    (['u', 'xi'], 5)
    """
    name = _check_name(name)
    eta = _positive(eta, "eta", "the gradient-dynamics gain")
    u0 = check_real(u0, "u0")
    design = _design(system, lambdas, True)
    tag = name.replace("-", "_")
    u, xi = sp.Symbol("u_" + tag, real=True), sp.Symbol("xi_" + tag, real=True)
    a = design.decoupling
    residual = a * u + design.J + design.integral_terms([xi])
    return controller_block(
        design,
        u,
        states=[u, xi],
        dynamics=[-eta * a * residual, design.error],
        state_names=["u", "xi"],
        x0={"u": u0},
        kind="izgd",
        name=name,
        settings={"eta": eta},
    )
