"""The robust ZD family, built with :func:`controller_block` for any ``p x m``.

Every law here starts from the ZD design of :func:`~zdcontrol.zd_design`
(written here for one output; with several outputs each error ``e_i`` has its
own polynomial, ``a`` is the decoupling matrix ``A`` and a division by ``a``
is the solution of ``A u = ...``, see :mod:`zdcontrol.design.laws`):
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
  C1 blend in between (no switching event, so nothing to chatter); for
  several outputs the measure ``a^2 / delta^2`` is ``det(A A^T) /
  delta^{2p}``.
- **Regularization** (:func:`regularized_zd_controller`): the damped
  least-squares solution ``u = -a J / (a^2 + epsilon)`` of ``a u + J = 0``,
  finite everywhere.

Integral-enhanced ZGD (:func:`integral_zgd_controller`) combines the
integral state with the ZGD gradient dynamics.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from ..design.laws import Law, regularized_law, zg_law
from ..design.record import ZDDesign, zd_design
from ..design.terms import error_stages_of
from ..exceptions import DesignError
from .block import ControllerBlock, controller_block
from .controllers import (
    check_name,
    gradient_family,
    initial_commands,
    own_symbols,
    positive,
)

__all__ = [
    "error_stages",
    "integral_zgd_controller",
    "regularized_zd_controller",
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
        From :func:`~zdcontrol.zd_design` on a symbolic model; its lambdas,
        in order, are ``lambda_1 .. lambda_n``.
    integrals : sequence of sympy.Expr, optional
        ``xi_1 .. xi_m`` (``m = design.order - design.degree``); for several
        outputs one such sequence per output.

    Returns
    -------
    tuple of sympy.Expr
        ``(e_1, ..., e_n)`` (symbolic parameters); one such tuple per output
        for several outputs.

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
    p = len(design.outputs)
    groups = [list(integrals)] if p == 1 else [list(g) for g in integrals] or [[]] * p
    system = design.system
    stages = []
    for i, (o, group) in enumerate(zip(design.outputs, groups, strict=True)):
        m = o.order - o.degree
        if len(group) != m:
            raise DesignError(
                f"a design of order {o.order} on relative degree {o.degree} has "
                f"{m} integral(s) of the error as its base, got {len(group)}"
            )
        chain = [system.lie(i, k) for k in range(o.degree)]
        refs = o.reference_symbols
        stages.append(error_stages_of(o, chain, refs, o.error, group))
    return stages[0] if p == 1 else tuple(stages)


def zg_controller(
    system,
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
    Several outputs: ``-J a / (a^2 + ...)`` is ``-A^T (A A^T + (1 - w)
    delta^2 I)^{-1} J`` and ``a^2 / delta^2`` is ``det(A A^T) / delta^{2p}``
    (see :func:`~zdcontrol.design.laws.zg_law`).

    Parameters
    ----------
    system : Model
        The design model.
    lambdas : float or sequence
        ZD design parameters (``r`` of them, or one number; one item per
        output for several outputs).
    eta : float
        Gradient gain > 0 (stiff when ``eta a^2`` is large: the compiled
        LSODA handles it).
    delta : float
        Threshold on ``|a(x)|`` > 0.
    u0 : float or sequence of float, default 0.0
        Initial value of ``v`` (one per input for several inputs).
    name : str, default "zg"
        Block name.

    Returns
    -------
    ControllerBlock
        State ``v`` (``v[0] .. v[m-1]`` for several inputs), outputs named
        like the plant's inputs; ``design.kind`` is ``"zg"``,
        ``design.settings`` is ``{"eta": ..., "delta": ...}``.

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
    name = check_name(name)
    eta = positive(eta, "eta", "the gradient-dynamics gain")
    delta = positive(delta, "delta", "the threshold on |a(x)| below which ZGD acts")
    design = zd_design(system, lambdas)
    m = design.system.ninputs
    start = initial_commands(u0, m)
    names = ["v"] if m == 1 else [f"v[{j}]" for j in range(m)]
    return controller_block(
        design,
        Law(zg_law, (("eta", eta), ("delta", delta))),
        states=own_symbols("v", name, m),
        state_names=names,
        x0=dict(zip(names, start, strict=True)),
        kind="zg",
        name=name,
        settings={"eta": eta, "delta": delta},
    )


def regularized_zd_controller(
    system, lambdas, epsilon: float, name: str = "rzd"
) -> ControllerBlock:
    """The regularized (damped least-squares) ZD law ``u = -a J / (a^2 + epsilon)``.

    It minimizes ``(a u + J)^2 + epsilon u^2`` (Nakamura-Hanafusa / Wampler
    damping), the static counterpart of ZGD's equilibrium: finite on the DBZ
    set (``u = 0`` where ``a = 0``), and the ZD law up to the factor ``a^2 /
    (a^2 + epsilon)`` away from it. It leaves the residual ``a u + J =
    epsilon J / (a^2 + epsilon)`` in the ZD equation, so the tracking error
    grows with ``epsilon / a^2``. Several outputs: ``u = -A^T (A A^T +
    epsilon I)^{-1} J``.

    Parameters
    ----------
    system : Model
        The design model.
    lambdas : float or sequence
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
    name = check_name(name)
    epsilon = positive(epsilon, "epsilon", "the damping of the least-squares law")
    return controller_block(
        zd_design(system, lambdas),
        Law(regularized_law, (("epsilon", epsilon),)),
        kind="rzd",
        name=name,
        settings={"epsilon": epsilon},
    )


integral_zgd_controller = gradient_family(
    "integral_zgd_controller",
    __name__,
    "izgd",
    """Integral-enhanced ZGD: ZGD on the order ``r + 1`` ZD equation of ``xi``.

``du/dt = -eta a (a u + J + c_{r+1} xi)``, ``dxi/dt = e``: the gradient
dynamics of :func:`~zdcontrol.zgd_controller` on the integral-enhanced
ZD equation, so it needs no division by ``a`` and rejects constant input
disturbances like ``zd_controller(..., integral=True)`` (when ``u``
reaches the ZD solution). Several outputs: ``du/dt = -eta A^T (A u + J +
C xi)`` with one ``xi_i`` per output.

Parameters
----------
system : Model
    The design model.
lambdas : float or sequence
    ``r + 1`` ZD design parameters, or one number (one item per output).
eta : float
    Gradient gain > 0.
u0 : float or sequence of float, default 0.0
    Initial control value(s).
name : str, default "izgd"
    Block name.

Returns
-------
ControllerBlock
    States ``u`` (named like the plant's inputs) and ``xi`` (``xi1 ..``
    for several outputs); ``design.kind`` is ``"izgd"``.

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
""",
    integral=True,
)
