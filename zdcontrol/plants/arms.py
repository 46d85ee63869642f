"""Multi-joint manipulators: a rigid two-link arm, Spong's flexible-joint arm
and the underactuated Pendubot.

The rigid-body model is the planar two-link revolute arm of Spong, Hutchinson
and Vidyasagar, *Robot Modeling and Control* (Wiley 2006), Section 7.4.2
(general links: masses ``m_i``, lengths ``l_i``, centre-of-mass distances
``lc_i``, inertias ``I_i`` about the centres of mass)::

    M11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
    M12 = M21 = m2 (lc2^2 + l1 lc2 cos q2) + I2
    M22 = m2 lc2^2 + I2
    C = [[hq dq2, hq (dq1 + dq2)], [-hq dq1, 0]],  hq = -m2 l1 lc2 sin q2
    M(q) ddq + C(q, dq) dq + g(q) = tau

The defaults are uniform rods (``lc_i = l_i / 2``, ``I_i = m_i l_i^2 / 12``)
of 1 kg and 1 m.
"""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp

from ..base.validation import check_int, override_values
from ..exceptions import ArgumentError
from ..model.affine import AffineSystem

__all__ = ["ARM", "flexible_joint_arm", "pendubot", "two_link_arm"]

#: Uniform rods of 1 kg, 1 m; g = 9.81 m/s^2.
ARM: dict[str, float] = {
    "m1": 1.0,
    "m2": 1.0,
    "l1": 1.0,
    "l2": 1.0,
    "lc1": 0.5,
    "lc2": 0.5,
    "I1": 1.0 / 12.0,
    "I2": 1.0 / 12.0,
    "g": 9.81,
}
#: Joint stiffnesses and motor inertias of the flexible-joint arm.
FLEX: dict[str, float] = {"k1": 100.0, "k2": 100.0, "J1": 0.5, "J2": 0.5}


def _symbols():
    return {name: sp.Symbol(name, positive=True) for name in (*ARM, *FLEX)}


def _rigid(s, q, dq, gravity: str):
    q1, q2 = q
    m1, m2, l1, lc1, lc2 = s["m1"], s["m2"], s["l1"], s["lc1"], s["lc2"]
    I1, I2, g = s["I1"], s["I2"], s["g"]
    M = sp.Matrix(
        [
            [
                m1 * lc1**2
                + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2))
                + I1
                + I2,
                m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2,
            ],
            [m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2, m2 * lc2**2 + I2],
        ]
    )
    hq = -m2 * l1 * lc2 * sp.sin(q2)
    C = sp.Matrix([[hq * dq[1], hq * (dq[0] + dq[1])], [-hq * dq[0], 0]])
    if gravity == "horizontal":  # angles from the horizontal (SHV eq. 7.87)
        trig, sign = sp.cos, 1
    else:  # angles from the upward vertical: the origin is upright
        trig, sign = sp.sin, -1
    gv = sp.Matrix(
        [
            sign * ((m1 * lc1 + m2 * l1) * g * trig(q1) + m2 * lc2 * g * trig(q1 + q2)),
            sign * m2 * lc2 * g * trig(q1 + q2),
        ]
    )
    return M, C, gv


def _inverse(M: sp.Matrix) -> sp.Matrix:
    det = sp.factor(M.det())
    return M.adjugate() / det


def _arm(defaults, params, what, gravity: str):
    """The symbols, angles, rates, rigid ``M, C, g`` and parameter values of an arm."""
    values = override_values(defaults, params, f"the parameters of {what}")
    s = _symbols()
    q = sp.symbols("q1 q2", real=True)
    dq = sp.symbols("dq1 dq2", real=True)
    M, C, gv = _rigid(s, q, dq, gravity)
    used = {s[k]: v for k, v in values.items()}
    return s, q, dq, M, C, gv, used


def _rigid_arm(params, what, gravity: str):
    """A rigid arm's angles, rates, ``f = [dq, ddq(tau = 0)]``, ``M^-1`` and values."""
    _, q, dq, M, C, gv, used = _arm(ARM, params, what, gravity)
    Minv = _inverse(M)
    f = [*dq, *(-Minv * (C * sp.Matrix(dq) + gv))]
    return q, dq, f, Minv, used


def two_link_arm(
    params: Mapping[str, float] | None = None, name: str = "arm"
) -> AffineSystem:
    """The planar two-link rigid arm (Spong-Hutchinson-Vidyasagar), two torques.

    States ``q1, q2, dq1, dq2`` (joint angles from the horizontal and their
    rates), inputs ``tau1, tau2``, outputs ``y1 = q1``, ``y2 = q2``; vector
    relative degree ``(2, 2)`` and decoupling matrix ``M(q)^{-1}``.

    Parameters
    ----------
    params : mapping of str to float, optional
        Overrides of :data:`ARM` (``m1, m2, l1, l2, lc1, lc2, I1, I2, g``).
    name : str, default "arm"
        System name.

    Returns
    -------
    AffineSystem
        The arm, its parameters' values in ``params``.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For an unknown parameter name or a bad value.

    Examples
    --------
    >>> arm = two_link_arm()
    >>> arm.vector_relative_degree().degrees, arm.inputs
    ((2, 2), ('tau1', 'tau2'))
    """
    q, dq, f, Minv, used = _rigid_arm(params, "two_link_arm", "horizontal")
    G = sp.zeros(2, 2).col_join(Minv)
    return AffineSystem(
        [*q, *dq], f, G, list(q), params=used, name=name, inputs=["tau1", "tau2"]
    )


def flexible_joint_arm(
    links: int = 2, params: Mapping[str, float] | None = None, name: str = "flexarm"
) -> AffineSystem:
    """Spong's flexible-joint arm (1987) with two links: 8 states, 2 motors.

    ``M(q) ddq + C(q, dq) dq + g(q) + K (q - th) = 0`` and ``J ddth + K (th -
    q) = u``, with the rigid two-link ``M, C, g`` of :func:`two_link_arm`,
    ``K = diag(k1, k2)`` the joint stiffnesses and ``J = diag(J1, J2)`` the
    motor inertias (Spong, "Modeling and control of elastic joint robots",
    J. Dyn. Sys. Meas. Control 109, 1987). States ``q1, q2, dq1, dq2, th1,
    th2, dth1, dth2``; inputs ``u1, u2`` (motor torques); outputs the link
    angles ``q1, q2``. Vector relative degree ``(4, 4)``, decoupling matrix
    ``M(q)^{-1} K J^{-1}``.

    Parameters
    ----------
    links : int, default 2
        Number of links; only 2 is provided.
    params : mapping of str to float, optional
        Overrides of :data:`ARM` and ``k1, k2, J1, J2``.
    name : str, default "flexarm"
        System name.

    Returns
    -------
    AffineSystem
        The eight-state arm, its parameters' values in ``params``.

    Raises
    ------
    ArgumentError
        For ``links != 2`` or an unknown parameter.

    Examples
    --------
    >>> arm = flexible_joint_arm()
    >>> arm.nstates, arm.vector_relative_degree().degrees
    (8, (4, 4))
    """
    links = check_int(links, "links", low=1)
    if links != 2:
        raise ArgumentError(
            f"flexible_joint_arm provides links=2 only, got links={links}; build "
            "other arms with AffineSystem from your own M, C, g"
        )
    s, q, dq, M, C, gv, used = _arm(
        {**ARM, **FLEX}, params, "flexible_joint_arm", "horizontal"
    )
    th = sp.symbols("th1 th2", real=True)
    dth = sp.symbols("dth1 dth2", real=True)
    K = sp.diag(s["k1"], s["k2"])
    Jm = sp.diag(s["J1"], s["J2"])
    spring = K * (sp.Matrix(q) - sp.Matrix(th))
    acc = -_inverse(M) * (C * sp.Matrix(dq) + gv + spring)
    motor = Jm.inv() * spring
    f = [*dq, *acc, *dth, *motor]
    G = sp.zeros(6, 2).col_join(Jm.inv())
    return AffineSystem(
        [*q, *dq, *th, *dth],
        f,
        G,
        list(q),
        params=used,
        name=name,
        inputs=["u1", "u2"],
    )


def pendubot(
    params: Mapping[str, float] | None = None, name: str = "pendubot"
) -> AffineSystem:
    """The Pendubot: the two-link arm with a motor at the shoulder only.

    Angles from the upward vertical (the origin is the upright equilibrium),
    states ``q1, q2, dq1, dq2``, input ``tau``, output the actuated angle
    ``y = q1`` (relative degree 2). Its zero dynamics are the second link
    balancing on a held first link: ``(m2 lc2^2 + I2) ddq2 = m2 lc2 g sin q2``,
    unstable (eigenvalues ``+-sqrt(m2 lc2 g / (m2 lc2^2 + I2))``): the ZD law
    tracks ``q1`` while ``q2`` falls, and the factories warn
    (:class:`~zdcontrol.ZeroDynamicsWarning`).

    Parameters
    ----------
    params : mapping of str to float, optional
        Overrides of :data:`ARM`, as for :func:`two_link_arm`.
    name : str, default "pendubot"
        System name.

    Returns
    -------
    AffineSystem
        The single-input arm, output ``y``.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        As :func:`two_link_arm`.

    Examples
    --------
    >>> zd_ = pendubot().zero_dynamics()
    >>> zd_.dimension, zd_.minimum_phase
    (2, False)
    """
    q, dq, f, Minv, used = _rigid_arm(params, "pendubot", "upright")
    G = sp.zeros(2, 1).col_join(Minv[:, 0])
    return AffineSystem(
        [*q, *dq], f, G, q[0], params=used, name=name, inputs=["tau"], output="y"
    )
