"""The rigid-body dynamics of a robot model, evaluated by Pinocchio.

:class:`PinocchioDynamics` (a base of
:class:`~zdcontrol.model.robot.RobotModel`) holds every evaluation of the
model: the forward dynamics (ABA), the inverse dynamics (RNEA) and the exact
solve of the laws (computed torque; for a frame the minimum-norm joint
acceleration with the self-motion damped), the mass matrix and ``M^-1``, the
gravity torque, the frame's kinematics (position, ``J v``, ``Jdot v``, ``J``)
and the conditioning of the decoupling matrix. The private methods take float
states and check nothing; the public ones check their arguments.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import lapack

from ..base.docstrings import shared
from ..base.validation import (
    check_choice,
    check_real,
)
from ..exceptions import (
    SingularityError,
)
from .robot_coordinates import RobotCoordinates
from .robot_records import DecouplingConditioning, DesignTerms, FrameKinematics

__all__ = ["KINEMATICS_CACHE", "REDUNDANCY", "PinocchioDynamics", "rank_tolerance"]

#: The solutions of the task-space ZD equation of a redundant arm
#: (see :meth:`~zdcontrol.model.robot.RobotModel.inverse_dynamics`).
REDUNDANCY = ("acceleration", "torque")

#: How many states' frame kinematics a thread keeps (oldest evicted first).
KINEMATICS_CACHE = 4

_EPS = float(np.finfo(float).eps)
#: The smallest Cholesky pivot of ``J J^T``, relative to its trace, at which
#: the self-motion projector is solved from the normal equations.
_WELL = 1e-8

# The docstring parts of the public methods (see zdcontrol.base.docstrings).
_DOCS = {
    "state": """Parameters
----------
x : array_like
    State ``[q, v]``.""",
    "positions": """Parameters
----------
x : array_like
    State ``[q, v]`` (``v`` is not used).""",
    "ur5": """>>> import numpy as np, zdcontrol as zd
>>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))""",
    "ur5_tool": """>>> import numpy as np, zdcontrol as zd
>>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")""",
}


def rank_tolerance(A: np.ndarray) -> float:
    """The singular value of ``A`` (``p x m``) at or below which it counts as zero.

    ``sqrt(p eps) ||A||_F``, relative to ``A``'s own size (the same arm in
    other units reads the same): about ``2.6e-8 ||A||_F`` for a frame's
    three outputs. Below it the solve of ``A A^T`` (condition number
    ``sigma_max^2 / sigma_min^2``) keeps no digit of a fraction ``p eps``
    of its trace, which is where the exact solve refuses (a Cholesky pivot
    at most ``p eps`` times the trace of ``A A^T``; a pivot bounds
    ``sigma_min`` from above, so every refused state reads as rank
    deficient).

    Examples
    --------
    >>> import numpy as np
    >>> round(float(rank_tolerance(np.eye(3)) / np.sqrt(np.finfo(float).eps)), 9)
    3.0
    """
    return math.sqrt(A.shape[0] * _EPS) * float(np.linalg.norm(A))


class PinocchioDynamics(RobotCoordinates):
    """The Pinocchio evaluations of a robot model (a base class).

    Reads ``_pin``, ``pin_model``, ``_local``, ``_damping``, ``_damped``,
    ``_zero``, ``_world``, ``_frame_id`` and ``frame`` of the model; its
    coordinates are those of its base
    :class:`~zdcontrol.model.robot_coordinates.RobotCoordinates`.
    """

    _pin: Any
    pin_model: Any
    _local: Any
    _damping: np.ndarray
    _damped: bool
    _zero: np.ndarray
    _world: Any
    _frame_id: int | None
    frame: str | None

    def _data(self):
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self.pin_model.createData()
        return data

    # -- numeric evaluation (no argument checks) ------------------------------
    def _qdd0(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = -self._damping * v if self._damped else self._zero
        return self._pin.aba(self.pin_model, self._data(), q, v, tau).copy()

    def _minv(self, q: np.ndarray) -> np.ndarray:
        return self._pin.computeMinverse(self.pin_model, self._data(), q).copy()

    def _kinematics(self, x: np.ndarray) -> FrameKinematics:
        """The frame's position, ``J v``, ``Jdot v`` and ``J`` at ``x``.

        One pass of Pinocchio's forward kinematics (with zero acceleration, so
        that the frame's classical acceleration is ``Jdot v``) and one frame
        Jacobian. The results of the last :data:`KINEMATICS_CACHE` states are
        kept per thread, keyed by the state's bytes, so the chain and the
        solve of one law evaluation share them, and so do the passes of one
        loop evaluation (python-control's first pass with zero inputs, the
        plant's output, the controller's law) and of the output samples.
        """
        key = x.tobytes()
        cache = getattr(self._local, "kinematics", None)
        if cache is None:
            cache = self._local.kinematics = {}
        kinematics = cache.get(key)
        if kinematics is not None:
            return kinematics
        pin, model, data = self._pin, self.pin_model, self._data()
        fid, world = self._frame_id, self._world
        q, v = self._split(x)
        pin.forwardKinematics(model, data, q, v, self._zero)
        position = pin.updateFramePlacement(model, data, fid).translation.copy()
        velocity = pin.getFrameVelocity(model, data, fid, world).linear
        bias = pin.getFrameClassicalAcceleration(model, data, fid, world).linear
        J = pin.computeFrameJacobian(model, data, q, fid, world)[:3]
        kinematics = FrameKinematics(q.copy(), v.copy(), position, velocity, bias, J)
        if len(cache) >= KINEMATICS_CACHE:
            del cache[next(iter(cache))]
        cache[key] = kinematics
        return kinematics

    def _rhs(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        q, v = self._split(x)
        tau = u - self._damping * v if self._damped else u
        acc = self._pin.aba(self.pin_model, self._data(), q, v, tau)
        out = np.empty(self.nq + self.nv)
        out[: self.nq] = self._qdot(x, v)
        out[self.nq :] = acc
        return out

    def _output(self, x: np.ndarray) -> np.ndarray:
        if self._frame_id is None:
            q, _ = self._split(x)
            return self._angles(q)
        return self._kinematics(x).position

    def _chain(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y, dy/dt)``."""
        if self._frame_id is None:
            q, v = self._split(x)
            return self._angles(q), v
        kinematics = self._kinematics(x)
        return kinematics.position, kinematics.velocity

    def _terms(self, x: np.ndarray) -> DesignTerms:
        q, v = self._split(x)
        qdd0 = self._qdd0(q, v)
        minv = self._minv(q)
        if self._frame_id is None:
            return DesignTerms(np.column_stack(self._chain(x)), qdd0, minv)
        kinematics = self._kinematics(x)
        J = kinematics.jacobian
        drift = J @ qdd0 + kinematics.bias
        return DesignTerms(np.column_stack(self._chain(x)), drift, J @ minv)

    def _singular(self, x) -> SingularityError:
        return SingularityError(
            f"the decoupling matrix J M^-1 of frame {self.frame!r} has lost rank at "
            "this state (a kinematic singularity of the arm: stretched elbow, wrist "
            "over the base axis...), so no torque gives the requested frame "
            "acceleration; model.conditioning(x) gives its singular values. Use a "
            "regularized law (ZGD, regularized ZD) to pass through",
            t=math.nan,
            x=x,
            tol=0.0,
            value=0.0,
        )

    def _minimum_norm(self, A: np.ndarray, rhs: np.ndarray, x) -> np.ndarray:
        """``A^T (A A^T)^-1 rhs``: the minimum-norm solution of ``A w = rhs``.

        ``A A^T`` is solved by LAPACK's Cholesky (``dposv``). Refused
        (:class:`SingularityError`) when ``A`` is numerically rank deficient:
        a Cholesky pivot at most ``p eps`` times the trace of ``A A^T``
        (``sigma_min / sigma_max`` below about ``1e-8``).
        """
        S = A @ A.T
        factor, w, info = lapack.dposv(S, rhs)
        p = rhs.size
        if info != 0:
            raise self._singular(x)
        pivot = min(factor[i, i] for i in range(p)) ** 2
        if pivot <= p * _EPS * sum(S[i, i] for i in range(p)):
            raise self._singular(x)
        return A.T @ w

    def _inverse_dynamics(
        self, x, acceleration, redundancy: str, null_damping: float
    ) -> np.ndarray:
        pin, model, data = self._pin, self.pin_model, self._data()
        k = null_damping
        if self._frame_id is None:
            q, v = self._split(x)
            tau = pin.rnea(model, data, q, v, acceleration)
            return tau + self._damping * v if self._damped else tau
        kinematics = self._kinematics(x)
        q, v, J = kinematics.q, kinematics.v, kinematics.jacobian
        if redundancy == "acceleration":
            rhs = acceleration - kinematics.bias
            if k:
                rhs = rhs + k * kinematics.velocity
            qdd = self._minimum_norm(J, rhs, x)
            if k:
                qdd = qdd - k * v
            tau = pin.rnea(model, data, q, v, qdd)
            return tau + self._damping * v if self._damped else tau
        A = J @ self._minv(q)
        rhs = acceleration - (J @ self._qdd0(q, v) + kinematics.bias)
        if not k:
            return self._minimum_norm(A, rhs, x)
        base = -k * (pin.crba(model, data, q) @ v)
        return self._minimum_norm(A, rhs + k * kinematics.velocity, x) + base

    def _damp_self_motion(self, x, u: np.ndarray, k: float) -> np.ndarray:
        """``u`` with the self-motion of a redundant arm damped at the rate ``k``.

        With ``a`` the joint acceleration ``u`` gives (ABA) and ``P`` the
        orthogonal projector onto the null space of the frame Jacobian
        ``J`` (from its SVD, rank by :func:`rank_tolerance`), the torque of
        the acceleration ``a - P (a + k v)``: its null-space part is ``-P k
        v`` (the ZD law's, ``redundancy="acceleration"``), its frame part
        ``J a`` unchanged, so ``A`` maps both torques to the same output
        acceleration. Joint outputs and non-redundant arms keep ``u``.

        Where ``J`` is well conditioned (every squared Cholesky pivot of
        ``J J^T`` above :data:`_WELL` times its trace: ``cond(J J^T)``
        below about ``1e8``, so the solve's relative error stays below about
        ``1e-8``), ``a - P (a + k v) = J^T (J J^T)^-1 J (a + k v) - k v``
        is solved by LAPACK's Cholesky (``dposv``), a third of the SVD's
        cost; near a singularity by the SVD.
        """
        if self._frame_id is None or self.nv <= 3:
            return u
        kinematics = self._kinematics(x)
        J = kinematics.jacobian
        q, v = kinematics.q, kinematics.v
        a = self._rhs(x, u)[self.nq :]
        w = a + k * v
        S = J @ J.T
        factor, y, info = lapack.dposv(S, J @ w)
        if info == 0 and np.min(np.diag(factor)) ** 2 > _WELL * np.trace(S):
            qdd = J.T @ y - k * v
        else:
            _, sigma, vt = np.linalg.svd(J)
            null = vt[int(np.sum(sigma > rank_tolerance(J))) :]
            qdd = a - null.T @ (null @ w)
        tau = self._pin.rnea(self.pin_model, self._data(), q, v, qdd)
        return tau + self._damping * v if self._damped else tau.copy()

    def _positions(self, x) -> np.ndarray:
        """Pinocchio's ``q`` of a state, checked."""
        q, _ = self._split(self._check_state(x))
        return q

    # -- public evaluation ----------------------------------------------------
    @shared(**_DOCS)
    def dynamics(self, x, u) -> np.ndarray:
        """The right-hand side ``dx/dt = f(x) + G(x) u`` (Pinocchio's ABA).

        %(state)s
        u : array_like
            Joint torques, one per joint.

        Returns
        -------
        numpy.ndarray
            ``[dq/dt, dv/dt]``.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For a state or torques of the wrong length, or a non-finite entry.

        Examples
        --------
        %(ur5)s
        >>> x = arm.state([0, -1, 1, 0, 0, 0])
        >>> hold = arm.inverse_dynamics(x, np.zeros(6))  # gravity torque
        >>> bool(np.allclose(arm.dynamics(x, hold), 0, atol=1e-9))
        True
        """
        state = self._check_state(x)
        torque = self._check_vector(u, "u", self.nv)
        return self._rhs(state, torque)

    @shared(**_DOCS)
    def output(self, x) -> np.ndarray:
        """The outputs ``y = h(x)``: joint positions or the frame's world position.

        %(state)s

        Returns
        -------
        numpy.ndarray
            One value per output: joint angles (rad) or positions (m), or
            the frame's ``x, y, z`` (m).

        Examples
        --------
        %(ur5_tool)s
        >>> arm.output(arm.state()).round(4)
        array([ 0.8173,  0.1914, -0.0055])
        """
        return self._output(self._check_state(x)).copy()  # not the cached array

    @shared(**_DOCS)
    def mass_matrix(self, x) -> np.ndarray:
        """The joint-space inertia matrix ``M(q)`` (Pinocchio's CRBA).

        %(positions)s

        Returns
        -------
        numpy.ndarray
            ``nv x nv``, symmetric positive definite.

        Examples
        --------
        %(ur5)s
        >>> M = arm.mass_matrix(arm.state([0, -1, 1, 0, 1, 0]))
        >>> bool(np.all(np.linalg.eigvalsh(M) > 0))
        True
        """
        M = self._pin.crba(self.pin_model, self._data(), self._positions(x))
        return np.triu(M) + np.triu(M, 1).T

    @shared(**_DOCS)
    def gravity_torque(self, x) -> np.ndarray:
        """The torque ``g(q)`` that holds the arm still against gravity (RNEA).

        %(positions)s

        Returns
        -------
        numpy.ndarray
            One torque per joint.

        Examples
        --------
        %(ur5)s
        >>> arm.gravity_torque(arm.state()).round(3)[:3]
        array([  0.   , -59.171, -15.684])
        """
        q = self._positions(x)
        return self._pin.computeGeneralizedGravity(
            self.pin_model, self._data(), q
        ).copy()

    @shared(**_DOCS)
    def chain(self, x) -> np.ndarray:
        """The outputs and their rates at a state: ``[y, dy/dt]``, ``p x 2``.

        The first two terms of :meth:`design_terms`, without the drift and
        the decoupling matrix (cheaper: forward kinematics and ``J v`` only).

        %(state)s

        Returns
        -------
        numpy.ndarray
            ``p x 2``: the outputs in the first column, their rates in the
            second.

        Examples
        --------
        %(ur5_tool)s
        >>> x = arm.state([0, -1, 1, 0, 1, 0], [0.1] * 6)
        >>> bool(np.array_equal(arm.chain(x), arm.design_terms(x).chain))
        True
        """
        return np.column_stack(self._chain(self._check_state(x)))

    @shared(**_DOCS)
    def design_terms(self, x) -> DesignTerms:
        """The chain, drift and decoupling matrix at a state (see :class:`DesignTerms`).

        %(state)s

        Returns
        -------
        DesignTerms

        Examples
        --------
        %(ur5_tool)s
        >>> terms = arm.design_terms(arm.state([0, -1, 1, 0, 1, 0]))
        >>> terms.chain.shape, terms.drift.shape, terms.decoupling.shape
        ((3, 2), (3,), (3, 6))
        """
        return self._terms(self._check_state(x))

    @shared(**_DOCS)
    def inverse_dynamics(
        self,
        x,
        acceleration,
        *,
        redundancy: str = "acceleration",
        null_damping: float = 1.0,
    ) -> np.ndarray:
        """The torque that gives the outputs a chosen second derivative.

        An exact solution ``u`` of ``drift + A u = acceleration`` (the ZD
        equation solved for ``u``). Joint outputs (``A = M^-1``, one solution):
        computed torque ``u = RNEA(q, v, acceleration) + D v``.

        A frame (``A = J M^-1``, ``3 x nv``): a redundant arm (``nv > 3``) has
        many solutions, which differ by torques in the null space of ``A``;
        they give the frame the same acceleration and differ in the joint
        motions that do not move the frame (the self-motion: the zero
        dynamics). ``redundancy`` chooses one, with the gain ``k =
        null_damping`` (1/s):

        - ``"acceleration"`` (default): the minimum-norm joint acceleration
          plus a damping of the self-motion, ``dv/dt = J^+ (acceleration -
          Jdot v) - (I - J^+ J) k v`` (``J^+ = J^T (J J^T)^-1``), then
          ``u = RNEA(q, v, dv/dt) + D v``. The null-space part decelerates
          the self-motion at the rate ``k``; with ``k = 0`` its speed is kept.
        - ``"torque"``: the minimum-norm torque ``u = A^T (A A^T)^-1
          (acceleration - drift)`` plus the projection onto the null space of
          ``A`` of ``-k M v``. Known to make the self-motion unstable
          (Hollerbach and Suh, IEEE J. Robot. Autom. 3(4), 1987): on the Panda,
          holding the hand still from a 0.7 rad/s self-motion, the joint speed
          grows past 30 rad/s within 0.25 s, with ``k = 0`` or ``k = 1``
          (tested). Provided because it is the textbook minimum-norm solution.

        %(state)s
        acceleration : array_like
            The wanted ``d2y/dt2``, one per output.
        redundancy : {"acceleration", "torque"}, default "acceleration"
            The solution chosen for a frame output (ignored for joint outputs).
        null_damping : float, default 1.0
            ``k >= 0`` (1/s), frame outputs only.

        Returns
        -------
        numpy.ndarray
            One torque per joint.

        Raises
        ------
        SingularityError
            If ``J`` has lost rank at ``x`` (a kinematic singularity); its
            ``t`` is NaN (no simulation time here) and ``x`` the state.
        ArgumentError, ArgumentTypeError
            For a wrong length, a non-finite entry, an unknown ``redundancy``
            or a negative ``null_damping``.

        Examples
        --------
        %(ur5_tool)s
        >>> x = arm.state([0, -1, 1, 0, 1, 0], [0.1] * 6)
        >>> terms = arm.design_terms(x)
        >>> for how in ("acceleration", "torque"):
        ...     u = arm.inverse_dynamics(x, [0.5, 0.0, -0.2], redundancy=how)
        ...     print(np.allclose(terms.drift + terms.decoupling @ u, [0.5, 0, -0.2]))
        True
        True
        """
        state = self._check_state(x)
        wanted = self._check_vector(
            acceleration, "acceleration", len(self.output_names)
        )
        how = check_choice(redundancy, "redundancy", REDUNDANCY)
        k = check_real(null_damping, "null_damping", low=0.0)
        return self._inverse_dynamics(state, wanted, how, k)

    @shared(**_DOCS)
    def conditioning(self, x) -> DecouplingConditioning:
        """Rank, singular values and condition number of ``A`` at a state.

        ``A = M^-1`` (joint outputs: positive definite, full rank at every
        state) or ``J M^-1`` (a frame: rank drops exactly where the frame
        Jacobian ``J`` does, at the arm's kinematic singularities). The rank
        is decided on ``M^-1``, or on ``J`` for a frame (``M^-1`` is
        invertible, so ``rank A = rank J``; the exact solve decides on
        ``J`` too): a singular value at most :func:`rank_tolerance`
        (``sqrt(p eps) ||J||_F``, relative to its size; every state where
        the exact solve refuses reads as rank deficient) counts as zero.
        The verdict is numeric, at this state only.

        %(state)s

        Returns
        -------
        DecouplingConditioning

        Examples
        --------
        The UR5's first three joints (wrist locked) moving the wrist:

        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(
        ...     zd.plants.example_urdf("ur5"), frame="wrist_1_link",
        ...     joints=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"])
        >>> arm.conditioning(arm.state([0, -1, 1])).rank
        3
        >>> arm.conditioning(arm.state([0, -1, 0])).rank  # elbow stretched
        2
        """
        state = self._check_state(x)
        q, _ = self._split(state)
        minv = self._minv(q)
        decided = minv if self._frame_id is None else self._kinematics(state).jacobian
        A = minv if self._frame_id is None else decided @ minv
        sigma = np.linalg.svd(A, compute_uv=False)
        tol = rank_tolerance(decided)
        rank = int(np.sum(np.linalg.svd(decided, compute_uv=False) > tol))
        smallest = float(sigma[-1])
        full = rank == min(A.shape)
        condition = float(sigma[0] / smallest) if full else math.inf
        what = "M^-1" if self._frame_id is None else f"J M^-1 of frame {self.frame!r}"
        verdict = (
            f"full rank {rank}"
            if full
            else f"rank {rank} < {min(A.shape)}: a kinematic singularity"
        )
        statement = (
            f"numeric, at this state only: the decoupling matrix {what} "
            f"({A.shape[0]} x {A.shape[1]}) has {verdict}, singular values "
            f"{np.array2string(sigma, precision=4)}, condition number {condition:.4g} "
            f"(rank tolerance {tol:.3g} on the singular values of "
            f"{'M^-1' if self._frame_id is None else 'J (rank A = rank J)'})"
        )
        return DecouplingConditioning(rank, sigma, condition, tol, statement)
