"""Symbolic dynamics of a URDF chain: ``M(q)``, ``C(q, dq)``, ``g(q)`` in sympy.

The joint axes, origins and link inertias come from Pinocchio's parsed
(and, for locked joints, reduced) model of a
:class:`~zdcontrol.model.urdf_source.RobotDescription`; the dynamics come
from a compact Lagrangian derivation written here in sympy:

- the body-frame velocity Jacobians of every link, by the recursion
  ``Jw_i = R_i^T Jw_p + a_i e_i^T`` (revolute) and
  ``Jv_i = R_i^T (Jv_p - [p_i]x Jw_p) + a_i e_i^T`` (prismatic), with ``R_i``
  and ``p_i`` the rotation and origin of joint ``i`` in its parent's frame
  and ``a_i`` its axis;
- ``M = sum_i m_i Jc_i^T Jc_i + Jw_i^T I_i Jw_i``, ``Jc_i = Jv_i - [c_i]x Jw_i``
  (``c_i`` the centre of mass, ``I_i`` the inertia about it, body frame);
- ``g = dV/dq`` with ``V = -sum_i m_i gravity . (world position of c_i)``;
- ``C`` from the Christoffel symbols of ``M``: ``C_kj = sum_i Gamma_ijk dq_i``,
  ``Gamma_ijk = (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) / 2``.

Every quantity is kept as a polynomial in ``cos q_j, sin q_j`` (revolute) and
``q_j`` (prismatic), reduced with ``sin^2 = 1 - cos^2`` after each product, so
the expressions stay small; coefficients below ``1e-13`` of the largest one of
the same matrix (rounding residue of the URDF's rotations) are dropped. The
accelerations are ``adj(M) (u - C dq - g - D dq) / det M``: one common
denominator, no nested inverse.

A continuous joint is an angle here (one state), unlike the numeric model's
``(cos, sin)`` pair.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..base.validation import check_real_array
from ..exceptions import ArgumentError, RelativeDegreeError
from .affine import AffineSystem
from .robot_names import RobotNames, robot_names
from .trig_ring import TrigRing
from .urdf_source import RobotDescription, near_names, pinocchio

__all__ = ["ChainDynamics", "chain_dynamics", "symbolic_robot"]

#: Relative size below which a coefficient is rounding residue.
_CHOP = 1e-13

#: Longest chain the symbolic route accepts (rigid, flexible).
MAX_JOINTS = {"rigid": 4, "flexible": 3}


@dataclass(frozen=True)
class ChainDynamics:
    """``M(q) ddq + C(q, dq) dq + g(q) = tau`` of a chain, in sympy.

    Parameters
    ----------
    q, dq : tuple of sympy.Symbol
        Joint coordinates (angles, displacements) and their rates.
    M : sympy.Matrix
        The inertia matrix, ``n x n``.
    C : sympy.Matrix
        The Coriolis/centrifugal matrix from the Christoffel symbols (so
        ``dM/dt - 2 C`` is skew-symmetric).
    g : sympy.Matrix
        The gravity torques, ``n x 1``.
    frame_position : sympy.Matrix or None
        The world position of the output frame, ``3 x 1``, when one was asked.

    Examples
    --------
    See :func:`chain_dynamics`.
    """

    q: tuple
    dq: tuple
    M: sp.Matrix
    C: sp.Matrix
    g: sp.Matrix
    frame_position: sp.Matrix | None


def _rotation(R: TrigRing, axis: list[list], j: int) -> list[list]:
    """``I + s [a]x + (1 - c) [a]x^2``: the rotation by ``q_j`` about ``axis``."""
    K = R.skew(axis)
    K2 = R.matmul(K, K)
    s, c = R.sin(j), R.cos(j)
    return [
        [
            R.reduce(
                R.number(float(row == col)) + s * K[row][col] + (1 - c) * K2[row][col]
            )
            for col in range(3)
        ]
        for row in range(3)
    ]


def _negated(A: list[list]) -> list[list]:
    return [[-a for a in row] for row in A]


def _chopped(R: TrigRing, A: list[list]) -> list[list]:
    flat = R.chop([e for row in A for e in row], _CHOP)
    width = len(A[0])
    return [flat[k : k + width] for k in range(0, len(flat), width)]


@dataclass(frozen=True)
class _Derived:
    """The dynamics as ring elements (see :class:`ChainDynamics`)."""

    ring: TrigRing
    M: list
    C: list
    g: list
    position: list | None


def _derive(description: RobotDescription, R: TrigRing, frame: str | None) -> _Derived:
    pin = pinocchio()
    model = description.model
    n = model.nv
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    gravity = R.matrix(model.gravity.linear)
    Jw = {0: R.matrix(np.zeros((3, n)))}
    Jv = {0: R.matrix(np.zeros((3, n)))}
    Rw = {0: R.matrix(np.eye(3))}
    pw = {0: R.matrix(np.zeros(3))}
    M = R.matrix(np.zeros((n, n)))
    V = R.ring.zero
    for i in range(1, model.njoints):
        j, parent = i - 1, model.parents[i]
        placement = model.jointPlacements[i]
        R0 = R.matrix(placement.rotation)
        p = R.matrix(placement.translation)
        S = np.asarray(data.joints[i].S).ravel()
        revolute = R.revolute[j]
        axis = R.matrix(S[3:] if revolute else S[:3])
        if revolute:
            rotation = R.matmul(R0, _rotation(R, axis, j))
        else:
            rotation = R0
            shift = R.matmul(R0, axis)
            p = [[p[k][0] + shift[k][0] * R.coordinate(j)] for k in range(3)]
        Rt = R.transpose(rotation)
        Jw[i] = R.matmul(Rt, Jw[parent])
        lever = R.matmul(R.skew(p), Jw[parent])
        Jv[i] = R.matmul(Rt, R.add(Jv[parent], _negated(lever)))
        driven = Jw[i] if revolute else Jv[i]
        for k in range(3):
            driven[k][j] = driven[k][j] + axis[k][0]
        Rw[i] = R.matmul(Rw[parent], rotation)
        pw[i] = R.add(pw[parent], R.matmul(Rw[parent], p))
        inertia = model.inertias[i]
        mass = R.number(inertia.mass)
        com = R.matrix(inertia.lever)
        Jc = R.add(Jv[i], _negated(R.matmul(R.skew(com), Jw[i])))
        kinetic = R.add(
            [[mass * e for e in row] for row in R.matmul(R.transpose(Jc), Jc)],
            R.matmul(R.transpose(Jw[i]), R.matmul(R.matrix(inertia.inertia), Jw[i])),
        )
        M = R.add(M, kinetic)
        com_world = R.add(pw[i], R.matmul(Rw[i], com))
        V = V - mass * R.matmul(R.transpose(gravity), com_world)[0][0]
    M = _chopped(R, M)
    g = R.chop([R.diff(V, j) for j in range(n)], _CHOP)
    position = None
    if frame is not None:
        position = _frame_position(description, frame, Rw, pw, R)
    return _Derived(R, M, _coriolis(R, M), g, position)


def _coriolis(R: TrigRing, M: list[list]) -> list[list]:
    """``C_kj = sum_i (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i / 2``."""
    n = len(M)
    dM = [[[R.diff(e, j) for e in row] for row in M] for j in range(n)]
    C = [
        [
            sum(
                (
                    (dM[i][k][j] + dM[j][k][i] - dM[k][i][j]) * R.rate(i) * 0.5
                    for i in range(n)
                ),
                R.ring.zero,
            )
            for j in range(n)
        ]
        for k in range(n)
    ]
    return _chopped(R, C)


def _frame_position(description, frame: str, Rw, pw, R: TrigRing) -> list:
    model = description.model
    names = [f.name for f in model.frames]
    if frame not in names:
        raise ArgumentError(
            f"{description.source!r} has no frame {frame!r}; "
            + near_names(frame, names, "frames")
            + " (links and joints of the URDF are frames)"
        )
    info = model.frames[model.getFrameId(frame)]
    parent = int(info.parentJoint)
    offset = R.matrix(info.placement.translation)
    column = R.add(pw[parent], R.matmul(Rw[parent], offset))
    position = R.chop([row[0] for row in column], _CHOP)
    moving = any(R.diff(e, j) for e in position for j in range(len(R.q)))
    if parent == 0 or not moving:
        raise RelativeDegreeError(
            f"frame {frame!r} of {description.source!r} does not move with the "
            f"joints {list(description.joints)} (its position does not depend on "
            "them: it is on a fixed or locked part of the robot, or on the axis of "
            "the joints that move it), so its position has no relative degree; "
            "choose a frame on a moving link"
        )
    return position


def chain_dynamics(
    description: RobotDescription,
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    *,
    frame: str | None = None,
) -> ChainDynamics:
    """``M, C, g`` (and a frame's position) of a described chain, in sympy.

    Parameters
    ----------
    description : RobotDescription
        The checked chain (its reduced Pinocchio model gives the axes,
        origins, inertias and gravity).
    q, dq : sequence of sympy.Symbol
        The joint coordinates and rates to write the result in.
    frame : str, optional
        A frame whose world position to derive too.

    Returns
    -------
    ChainDynamics

    Raises
    ------
    ArgumentError
        If ``frame`` is not a frame of the robot.
    RelativeDegreeError
        If ``frame`` does not move with the joints.

    Examples
    --------
    One link (1 kg, centre of mass 0.5 m from a horizontal hinge):

    >>> import sympy as sp
    >>> from zdcontrol.model.urdf_source import describe_robot
    >>> text = '''<robot name="one"><link name="base"/><link name="arm">
    ...   <inertial><mass value="1"/><origin xyz="0.5 0 0"/>
    ...   <inertia ixx="0" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    ... </link><joint name="hinge" type="continuous"><parent link="base"/>
    ...   <child link="arm"/><axis xyz="0 -1 0"/></joint></robot>'''
    >>> th, w = sp.symbols("th w", real=True)
    >>> dyn = chain_dynamics(describe_robot(text, "one.urdf"), [th], [w])
    >>> dyn.M, dyn.g
    (Matrix([[0.35]]), Matrix([[4.905*cos(th)]]))
    """
    revolute = [kind != "prismatic" for kind in description.kinds]
    R = TrigRing(q, revolute, dq)
    d = _derive(description, R, frame)
    return ChainDynamics(
        tuple(q),
        tuple(dq),
        sp.Matrix([[R.expr(e) for e in row] for row in d.M]),
        sp.Matrix([[R.expr(e) for e in row] for row in d.C]),
        sp.Matrix([R.expr(e) for e in d.g]),
        None if d.position is None else sp.Matrix([R.expr(e) for e in d.position]),
    )


def _flexible_values(values, name: str, n: int, names: Sequence[str]) -> list[float]:
    array = check_real_array(values, name, ndim=1)
    if array.size != n:
        raise ArgumentError(
            f"{name} needs one value per kept joint ({n}: {list(names)}), got "
            f"{array.size}"
        )
    if np.any(array <= 0):
        raise ArgumentError(f"every {name} value must be > 0, got {array.tolist()}")
    return [float(v) for v in array]


def symbolic_robot(
    description: RobotDescription,
    *,
    frame: str | None = None,
    stiffness=None,
    motor_inertia=None,
    name: str | None = None,
) -> AffineSystem:
    """An :class:`~zdcontrol.AffineSystem` of a described chain (rigid or flexible).

    Rigid: states ``q, dq``, inputs the joint torques,
    ``ddq = adj(M) (u - C dq - g - D dq) / det M``. Flexible joints (Spong
    1987, given ``stiffness`` and ``motor_inertia``): states ``q, dq, th,
    dth`` (link and motor angles), inputs the motor torques,
    ``M ddq + C dq + g + D dq = K (th - q)`` and ``B ddth + K (th - q) = u``,
    ``K = diag(k_j)``, ``B = diag(B_j)`` named parameters (their values as
    defaults); relative degree 4 per joint output.

    Parameters
    ----------
    description : RobotDescription
        The checked chain.
    frame : str, optional
        Output the world position of this frame; default the joint positions.
    stiffness, motor_inertia : array_like, optional
        One value > 0 per joint each (N m/rad, kg m^2); give both for flexible
        joints, neither for a rigid arm.
    name : str, optional
        Model name (default the URDF's robot name).

    Returns
    -------
    AffineSystem
        ``x = (q, dq)`` for a rigid chain, ``(q, dq, th, dth)`` (link, then motor
        angles) for a flexible one; M(q), C(q, dq) and g(q) in closed form.

    Raises
    ------
    ArgumentError
        For ``stiffness`` / ``motor_inertia`` of the wrong length, not
        positive, or only one of them; for a chain longer than the symbolic
        route takes (4 rigid joints, 3 flexible ones); for an unknown frame.
    RelativeDegreeError
        If ``frame`` does not move with the joints.

    Examples
    --------
    >>> from zdcontrol.model.urdf_source import describe_robot, read_urdf
    >>> from zdcontrol.plants import example_urdf
    >>> path = example_urdf("ur5")
    >>> robot = describe_robot(read_urdf(path), str(path),
    ...                        joints=["shoulder_lift_joint", "elbow_joint"])
    >>> arm = symbolic_robot(robot, stiffness=[300, 200], motor_inertia=[0.5, 0.4])
    >>> arm.nstates, arm.inputs
    (8, ('u_shoulder_lift_joint', 'u_elbow_joint'))
    """
    n = description.model.nv
    flexible = stiffness is not None or motor_inertia is not None
    if flexible and (stiffness is None or motor_inertia is None):
        raise ArgumentError(
            "flexible joints need both stiffness= and motor_inertia= (one value per "
            "joint each); give neither for a rigid arm"
        )
    kind = "flexible" if flexible else "rigid"
    if n > MAX_JOINTS[kind]:
        why = (
            "use the numeric model zd.plants.from_urdf (rigid joints, any chain)"
            if kind == "rigid"
            else "flexible joints exist on the symbolic route only: their "
            "relative degree 4 needs the fourth derivative of the link angles, "
            "whose expressions grow too fast beyond 3 joints, and numerically the "
            "second derivatives of the forward dynamics, which Pinocchio does not "
            "provide"
        )
        raise ArgumentError(
            f"the symbolic route takes chains of at most {MAX_JOINTS[kind]} {kind} "
            f"joints; {description.source!r} keeps {n} ({list(description.joints)}). "
            f"Lock joints with joints=[...], or {why}"
        )
    p = n if frame is None else 3
    names = robot_names(description.joints, [False] * n, p, flexible=flexible)
    q = sp.symbols(names.positions, real=True)
    dq = sp.symbols(names.velocities, real=True)
    revolute = [kind != "prismatic" for kind in description.kinds]
    R = TrigRing(q, revolute, dq)
    d = _derive(description, R, frame)
    adj, det = R.adjugate_determinant(d.M)
    adj = _chopped(R, adj)
    (det,) = R.chop([det], _CHOP)
    Cdq = R.matmul(d.C, [[R.rate(j)] for j in range(n)])
    bias = [
        Cdq[j][0] + d.g[j] + R.number(description.damping[j]) * R.rate(j)
        for j in range(n)
    ]
    parts = _Parts(R, adj, det, bias)
    outputs = list(q) if d.position is None else [R.expr(e) for e in d.position]
    model_name = description.robot if name is None else name
    if not flexible:
        return AffineSystem(
            [*q, *dq],
            [*dq, *parts.accelerations(())],
            sp.zeros(n, n).col_join(parts.inverse()),
            outputs,
            name=model_name,
            inputs=list(names.inputs),
        )
    return _flexible(
        description, names, parts, q, dq, outputs, model_name, stiffness, motor_inertia
    )


@dataclass(frozen=True)
class _Parts:
    """``adj(M)``, ``det M`` and the bias torques ``C dq + g + D dq`` (ring)."""

    ring: TrigRing
    adj: list
    det: object
    bias: list

    def inverse(self) -> sp.Matrix:
        """``M^-1 = adj(M) / det M``."""
        R = self.ring
        det = R.expr(self.det)
        return sp.Matrix([[R.expr(a) / det for a in row] for row in self.adj])

    def accelerations(self, extra: Sequence[sp.Expr]) -> list:
        """``adj(M) (extra - bias) / det M`` (``extra`` torques, e.g. springs)."""
        R = self.ring
        det = R.expr(self.det)
        n = len(self.adj)
        torques = [(extra[j] if extra else 0) - R.expr(self.bias[j]) for j in range(n)]
        return [
            sp.Add(*(R.expr(self.adj[i][j]) * torques[j] for j in range(n))) / det
            for i in range(n)
        ]


def _flexible(
    description: RobotDescription,
    names: RobotNames,
    parts: _Parts,
    q: Sequence[sp.Symbol],
    dq: Sequence[sp.Symbol],
    outputs: list,
    model_name: str,
    stiffness: Any,
    motor_inertia: Any,
) -> AffineSystem:
    n = len(q)
    k_values = _flexible_values(stiffness, "stiffness", n, description.joints)
    b_values = _flexible_values(motor_inertia, "motor_inertia", n, description.joints)
    th = sp.symbols(names.motor_positions, real=True)
    dth = sp.symbols(names.motor_velocities, real=True)
    k = sp.symbols(names.stiffness, positive=True)
    B = sp.symbols(names.motor_inertia, positive=True)
    spring = [k[j] * (th[j] - q[j]) for j in range(n)]
    motor = [-spring[j] / B[j] for j in range(n)]
    G = sp.zeros(3 * n, n).col_join(sp.diag(*[1 / b for b in B]))
    params = dict(zip(k, k_values, strict=True)) | dict(zip(B, b_values, strict=True))
    return AffineSystem(
        [*q, *dq, *th, *dth],
        [*dq, *parts.accelerations(spring), *dth, *motor],
        G,
        outputs,
        params=params,
        name=model_name,
        inputs=list(names.inputs),
    )
