"""A robot arm from its URDF, evaluated numerically by Pinocchio.

:class:`RobotModel` is the numeric kind of :class:`~zdcontrol.model.base.Model`:
``dx/dt = f(x) + G(x) u`` is the rigid-body dynamics of a serial chain,
``M(q) dv/dt + C(q, v) v + g(q) + D v = u``, with every quantity computed by
Pinocchio's algorithms (ABA for the forward dynamics, RNEA for the inverse
dynamics, ``computeMinverse`` for ``M^-1``, frame Jacobians and the frame's
classical acceleration for ``J`` and ``Jdot v``); no rigid-body algorithm is
written here. ``D`` is the viscous damping of the URDF's joints.

The state is Pinocchio's configuration ``q`` followed by the joint
velocities ``v``: a revolute or prismatic joint has one entry of ``q``, a
continuous joint two, ``(cos theta, sin theta)``, so that ``nq >= nv``; the
models normalize each pair before every evaluation, and its time derivative
is ``(-sin theta, cos theta) omega``. The inputs are the joint torques (forces
for prismatic joints). The outputs are the joint positions (``y = q``, the
angle ``atan2(sin, cos)`` for a continuous joint: ``p = nv`` outputs) or the
position of a frame in the world (``p = 3``). See
:mod:`zdcontrol.model.robot_names` for the names.

Every output has relative degree 2. The design terms at a state are the chain
``(y, dy/dt)``, the drift ``d2y/dt2`` at ``u = 0`` and the decoupling matrix
``A`` with ``d2y/dt2 = drift + A u``: for joint outputs ``drift = ABA(q, v, -D v)``
and ``A = M^-1``; for a frame ``drift = J ABA(q, v, -D v) + Jdot v`` and
``A = J M^-1`` (``3 x nv``), ``J`` the linear rows of the frame Jacobian in
the world-aligned frame.
"""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass

import control as ct
import numpy as np
import sympy as sp
from scipy.linalg import lapack

from ..base.validation import (
    check_choice,
    check_real,
    check_real_array,
    override_values,
)
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ModelWarning,
    RelativeDegreeError,
    SingularityError,
)
from .base import Model
from .robot_design import RobotAlgebra, RobotDecoupling, decoupling_case
from .robot_names import output_names, robot_names
from .robot_reach import PathReach, check_path, path_reach
from .structure import VectorRelativeDegree, vector_relative_degree
from .urdf_source import RobotDescription, describe_robot, near_names, pinocchio

__all__ = [
    "PAYLOAD",
    "REDUNDANCY",
    "DecouplingConditioning",
    "DesignTerms",
    "RobotModel",
]

#: The one parameter of a robot model: a point mass (kg) carried at its
#: payload frame (see :class:`RobotModel`), 0 by default.
PAYLOAD = sp.Symbol("payload", real=True)

#: The solutions of the task-space ZD equation of a redundant arm
#: (see :meth:`RobotModel.inverse_dynamics`).
REDUNDANCY = ("acceleration", "torque")

#: Seed of the configurations sampled to check a frame output.
_SEED = 20231605

_EPS = float(np.finfo(float).eps)

#: A frame whose Jacobian stays below this (m per rad) at every sampled
#: configuration does not move with the joints.
_FIXED_FRAME_TOL = 1e-12


@dataclass(frozen=True)
class DesignTerms:
    """The design terms of a robot model at one state, numerically.

    Every output has relative degree 2, so ``d2y/dt2 = drift + decoupling @ u``.

    Parameters
    ----------
    chain : numpy.ndarray
        ``p x 2``: column 0 the outputs ``y``, column 1 their rates ``dy/dt``
        (``L_f^0 h`` and ``L_f^1 h``).
    drift : numpy.ndarray
        ``p``: ``d2y/dt2`` at zero torque (``L_f^2 h``).
    decoupling : numpy.ndarray
        ``p x m``: ``M^-1`` for joint outputs, ``J M^-1`` for a frame
        (``L_G L_f h``).

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
    >>> x = arm.state([0, -1, 1, 0, 1, 0])
    >>> terms = arm.design_terms(x)
    >>> bool(np.allclose(terms.decoupling @ arm.mass_matrix(x), np.eye(6)))
    True
    """

    chain: np.ndarray
    drift: np.ndarray
    decoupling: np.ndarray


@dataclass(frozen=True)
class _FrameKinematics:
    """Kinematics of the output frame at one state (world-aligned frame)."""

    q: np.ndarray
    v: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    bias: np.ndarray
    jacobian: np.ndarray


@dataclass(frozen=True)
class DecouplingConditioning:
    """Rank, singular values and condition number of the decoupling matrix.

    Numeric: computed by an SVD at one state, not proven for a set of states.

    Parameters
    ----------
    rank : int
        The numeric rank: singular values above ``tol``.
    singular_values : numpy.ndarray
        In decreasing order (``min(p, m)`` of them).
    condition_number : float
        Largest over smallest singular value (``inf`` at a singular state).
    tol : float
        numpy's rank tolerance ``sigma_max * max(p, m) * eps``.
    statement : str
        The verdict in words.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
    >>> c = arm.conditioning(arm.state([0, -1, 1, 0, 1, 0]))
    >>> c.rank, c.singular_values.shape
    (3, (3,))
    """

    rank: int
    singular_values: np.ndarray
    condition_number: float
    tol: float
    statement: str


class RobotModel(Model):
    """A robot arm from its URDF, numerically through Pinocchio.

    Build it with :func:`zdcontrol.plants.from_urdf`; the module docstring
    (:mod:`zdcontrol.model.robot`) states the model, its state and signals.

    Parameters
    ----------
    description : RobotDescription
        The checked, reduced robot
        (:func:`~zdcontrol.model.urdf_source.describe_robot`).
    frame : str, optional
        The frame whose world position is the output; default the joint
        positions.
    name : str, optional
        Model name (default the URDF's robot name).
    null_damping : float, default 1.0
        ``k >= 0`` (1/s): the damping of a redundant arm's self-motion in
        the exact solve of its laws (see :meth:`exact_torque`).
    payload_frame : str, optional
        Where the payload sits: a point mass at this frame's origin, added
        to the inertia of the link that carries the frame. Default the
        output frame, or for joint outputs the child link of the last joint.
    payload : float, default 0.0
        The payload's mass (kg, ``>= 0``): the model's one parameter
        ``payload`` (:data:`PAYLOAD`), so that a plant can carry another
        one than the model its controllers were designed on
        (``to_iosys(params={"payload": 1.0})``, :meth:`with_params`, the
        ``plant_params`` of a :class:`~zdcontrol.Scenario`).

    Raises
    ------
    ArgumentError
        If ``frame`` or ``payload_frame`` is not a frame of the robot (the
        nearest names are listed), ``payload_frame`` is on the fixed base,
        or ``payload`` is negative.
    RelativeDegreeError
        If ``frame`` does not move with the kept joints (its Jacobian is zero
        at every sampled configuration): its position has no relative degree.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
    >>> arm.nq, arm.nv, arm.noutputs, arm.inputs[:2]
    (6, 6, 3, ('tau_shoulder_pan_joint', 'tau_shoulder_lift_joint'))
    """

    symbolic = False

    def __init__(
        self,
        description: RobotDescription,
        *,
        frame: str | None = None,
        name: str | None = None,
        null_damping: float = 1.0,
        payload_frame: str | None = None,
        payload: float = 0.0,
    ):
        pin = self._pin = pinocchio()
        self.description = description
        self.pin_model = description.model
        self.name = description.robot if name is None else name
        self.joints = description.joints
        self.frame = frame
        self.nq, self.nv = int(self.pin_model.nq), int(self.pin_model.nv)
        self._local = threading.local()
        self._damping = description.damping.copy()
        self._damped = bool(np.any(self._damping))
        self._zero = np.zeros(self.nv)
        self._world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        self._index_continuous(description.continuous)
        self._frame_id = None if frame is None else self._find_frame(frame)
        p = self.nv if frame is None else 3
        self._names = robot_names(self.joints, description.continuous, p)
        self.states = tuple(sp.Symbol(n, real=True) for n in self._names.states)
        self.inputs = self._names.inputs
        self.output_names = output_names(p)
        self.null_damping = check_real(null_damping, "null_damping", low=0.0)
        mass = check_real(payload, "payload", low=0.0)
        self.params: dict = {PAYLOAD: mass}
        payload_id = self._find_payload_frame(payload_frame)
        self.payload_frame = str(self.pin_model.frames[payload_id].name)
        if mass:
            self.pin_model = _carrying(self.pin_model, payload_id, mass)
            self._local = threading.local()  # no Data of the unloaded model

    # -- the model interface --------------------------------------------------
    @property
    def nstates(self) -> int:
        """Number of states ``nq + nv``."""
        return self.nq + self.nv

    @property
    def ninputs(self) -> int:
        """Number of inputs (one torque per joint, ``nv``)."""
        return self.nv

    @property
    def noutputs(self) -> int:
        """Number of outputs: ``nv`` joint positions or 3 frame coordinates."""
        return len(self.output_names)

    @property
    def damping(self) -> np.ndarray:
        """The viscous joint damping ``D`` (diagonal), one value per joint."""
        return self._damping.copy()

    @property
    def torque_limits(self) -> np.ndarray:
        """The URDF's effort limits, one per input (``inf`` where none is given).

        The saturation of the inputs: ``|u_j| <= torque_limits[j]``. A limit
        of 0 (what URDF authors write when they give none) reads as ``inf``.
        """
        return _given(self.pin_model.effortLimit)

    @property
    def velocity_limits(self) -> np.ndarray:
        """The URDF's velocity limits, one per joint (``inf`` where none or 0)."""
        return _given(self.pin_model.velocityLimit)

    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` joint position limits in joint coordinates.

        Angles (rad) for revolute joints, metres for prismatic ones,
        ``(-inf, inf)`` for continuous joints.
        """
        low = np.array(self.pin_model.lowerPositionLimit, dtype=float)
        high = np.array(self.pin_model.upperPositionLimit, dtype=float)
        lower = np.full(self.nv, -np.inf)
        upper = np.full(self.nv, np.inf)
        lower[self._plain_v] = low[self._plain_q]
        upper[self._plain_v] = high[self._plain_q]
        return lower, upper

    # -- coordinates ----------------------------------------------------------
    def _index_continuous(self, continuous) -> None:
        plain_q, plain_v, cos_q, sin_q, cont_v = [], [], [], [], []
        for j, cont in enumerate(continuous):
            joint = self.pin_model.joints[j + 1]
            if cont:
                cos_q.append(joint.idx_q)
                sin_q.append(joint.idx_q + 1)
                cont_v.append(joint.idx_v)
            else:
                plain_q.append(joint.idx_q)
                plain_v.append(joint.idx_v)
        self._plain_q, self._plain_v = np.array(plain_q, int), np.array(plain_v, int)
        self._cos_q, self._sin_q = np.array(cos_q, int), np.array(sin_q, int)
        self._cont_v = np.array(cont_v, int)

    def _data(self):
        data = getattr(self._local, "data", None)
        if data is None:
            data = self._local.data = self.pin_model.createData()
        return data

    def _split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` of a float state, the ``(cos, sin)`` pairs normalized."""
        if not self._cos_q.size:
            return x[: self.nq], x[self.nq :]
        q = x[: self.nq].copy()
        norm = np.hypot(q[self._cos_q], q[self._sin_q])
        q[self._cos_q] /= norm
        q[self._sin_q] /= norm
        return q, x[self.nq :]

    def _angles(self, q: np.ndarray) -> np.ndarray:
        if not self._cos_q.size:
            return q
        angles = np.empty(self.nv)
        angles[self._plain_v] = q[self._plain_q]
        angles[self._cont_v] = np.arctan2(q[self._sin_q], q[self._cos_q])
        return angles

    def _qdot(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        qdot = np.empty(self.nq)
        qdot[self._plain_q] = v[self._plain_v]
        omega = v[self._cont_v]
        qdot[self._cos_q] = -x[self._sin_q] * omega
        qdot[self._sin_q] = x[self._cos_q] * omega
        return qdot

    def _check_state(self, x, what: str = "x") -> np.ndarray:
        state = check_real_array(x, what, ndim=1)
        if state.size != self.nstates:
            raise ArgumentError(
                f"{what} needs {self.nstates} entries (q: {self.nq}, v: {self.nv}) for "
                f"{self.name}, got {state.size}; build one with model.state(...)"
            )
        if self._cos_q.size:
            bad = np.hypot(state[self._cos_q], state[self._sin_q]) == 0
            if np.any(bad):
                joint = self.joints[int(self._continuous_joints()[bad][0])]
                raise ArgumentError(
                    f"{what} holds (cos, sin) = (0, 0) for the continuous joint "
                    f"{joint!r}; give (cos theta, sin theta), e.g. with "
                    "model.state(positions, velocities)"
                )
        return state

    def _continuous_joints(self) -> np.ndarray:
        return np.array(
            [j for j, c in enumerate(self.description.continuous) if c], int
        )

    def _check_vector(self, value, what: str, size: int) -> np.ndarray:
        vector = check_real_array(value, what, ndim=1)
        if vector.size != size:
            raise ArgumentError(f"{what} needs {size} entries, got {vector.size}")
        return vector

    def state(self, positions=None, velocities=None) -> np.ndarray:
        """The state for given joint positions and velocities.

        Parameters
        ----------
        positions : array_like, optional
            One per joint: angles (rad; any real for a continuous joint) or
            displacements (m); default zeros.
        velocities : array_like, optional
            One per joint; default zeros.

        Returns
        -------
        numpy.ndarray
            ``np.concatenate([q, v])`` with Pinocchio's ``q``.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For a wrong length or a non-finite value.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> kinova.state([0.0] * 6).round(3)  # (cos, sin) for continuous joints
        array([1., 0., 0., 0., 1., 0., 0., 1., 0., 0., 0., 0., 0., 0., 0.])
        """
        angles = (
            np.zeros(self.nv)
            if positions is None
            else self._check_vector(positions, "positions", self.nv)
        )
        rates = (
            np.zeros(self.nv)
            if velocities is None
            else self._check_vector(velocities, "velocities", self.nv)
        )
        q = np.empty(self.nq)
        q[self._plain_q] = angles[self._plain_v]
        q[self._cos_q] = np.cos(angles[self._cont_v])
        q[self._sin_q] = np.sin(angles[self._cont_v])
        return np.concatenate([q, rates])

    def positions(self, x) -> np.ndarray:
        """The joint positions (angles, displacements) of a state.

        Parameters
        ----------
        x : array_like
            A state ``[q, v]``.

        Returns
        -------
        numpy.ndarray
            One per joint (``atan2(sin, cos)`` for a continuous joint).

        Examples
        --------
        >>> import zdcontrol as zd
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> kinova.positions(kinova.state([3.0, 0.1, 0.2, -3.0, 0.3, 1.0])).round(6)
        array([ 3. ,  0.1,  0.2, -3. ,  0.3,  1. ])
        """
        q, _ = self._split(self._check_state(x))
        return self._angles(q)

    # -- frames ---------------------------------------------------------------
    def _find_frame(self, frame) -> int:
        if not isinstance(frame, str):
            raise ArgumentTypeError(
                "frame must be a frame name (str), got "
                f"{type(frame).__name__} {frame!r}"
            )
        names = [f.name for f in self.pin_model.frames]
        if frame not in names:
            raise ArgumentError(
                f"{self.description.source!r} has no frame {frame!r}; "
                + near_names(frame, names, "frames")
                + " (links and joints of the URDF are frames)"
            )
        fid = int(self.pin_model.getFrameId(frame))
        if self._frame_is_fixed(fid):
            moving = [f.name for f in self.pin_model.frames if f.parentJoint == self.nv]
            raise RelativeDegreeError(
                f"frame {frame!r} of {self.description.source!r} does not move with "
                f"the joints {list(self.joints)} (its Jacobian is zero at every "
                "sampled configuration: it is on a fixed or locked part of the "
                "robot, or on the axis of the joints that move it), so its position "
                "has no relative degree; choose a frame on a moving link, e.g. "
                f"one of {moving[-4:]}"
            )
        return fid

    def _find_payload_frame(self, frame) -> int:
        if frame is None:
            if self._frame_id is not None:
                return self._frame_id
            last = self.pin_model.njoints - 1
            bodies = [
                k
                for k, f in enumerate(self.pin_model.frames)
                if f.parentJoint == last and f.type == self._pin.FrameType.BODY
            ]
            return bodies[0]
        if not isinstance(frame, str):
            raise ArgumentTypeError(
                "payload_frame must be a frame name (str), got "
                f"{type(frame).__name__} {frame!r}"
            )
        names = [f.name for f in self.pin_model.frames]
        if frame not in names:
            raise ArgumentError(
                f"{self.description.source!r} has no frame {frame!r} to carry the "
                "payload; " + near_names(frame, names, "frames")
            )
        fid = int(self.pin_model.getFrameId(frame))
        if self.pin_model.frames[fid].parentJoint == 0:
            raise ArgumentError(
                f"payload_frame {frame!r} is on the fixed base of "
                f"{self.description.source!r} (or on a locked part before the first "
                "kept joint), where a payload changes nothing; choose a frame on a "
                "moving link, e.g. the flange"
            )
        return fid

    def with_params(self, params) -> RobotModel:
        """The same robot with other parameter values (the payload).

        Parameters
        ----------
        params : mapping of str to float
            ``{"payload": mass}`` (kg, ``>= 0``).

        Returns
        -------
        RobotModel
            The URDF's arm carrying that payload at :attr:`payload_frame`
            (the payload of this model is replaced, not added to).

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For an unknown name, or a value that is not a finite real ``>= 0``.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> heavy = arm.with_params({"payload": 2.0})
        >>> heavy.param_values, heavy.payload_frame
        ({'payload': 2.0}, 'wrist_3_link')
        >>> bool(heavy.gravity_torque(heavy.state())[1] < arm.gravity_torque(
        ...     arm.state())[1])
        True
        """
        values = override_values(
            self.param_values, params, f"the parameters of {self.name}"
        )
        return RobotModel(
            self.description,
            frame=self.frame,
            name=self.name,
            null_damping=self.null_damping,
            payload_frame=self.payload_frame,
            payload=values[PAYLOAD.name],
        )

    def _sample_states(self, count: int) -> list[np.ndarray]:
        rng = np.random.default_rng(_SEED)
        low, high = self.position_limits
        low = np.maximum(low, -math.pi)
        high = np.minimum(high, math.pi)
        return [self.state(rng.uniform(low, high)) for _ in range(count)]

    def _frame_is_fixed(self, fid: int) -> bool:
        pin = self._pin
        if self.pin_model.frames[fid].parentJoint == 0:
            return True
        data = self._data()
        for x in self._sample_states(8):
            q, _ = self._split(x)
            J = pin.computeFrameJacobian(self.pin_model, data, q, fid, self._world)
            if np.max(np.abs(J[:3])) > _FIXED_FRAME_TOL:
                return False
        return True

    # -- numeric evaluation (no argument checks) ------------------------------
    def _qdd0(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = -self._damping * v if self._damped else self._zero
        return self._pin.aba(self.pin_model, self._data(), q, v, tau).copy()

    def _minv(self, q: np.ndarray) -> np.ndarray:
        return self._pin.computeMinverse(self.pin_model, self._data(), q).copy()

    def _kinematics(self, x: np.ndarray) -> _FrameKinematics:
        """The frame's position, ``J v``, ``Jdot v`` and ``J`` at ``x``.

        One pass of Pinocchio's forward kinematics (with zero acceleration, so
        that the frame's classical acceleration is ``Jdot v``) and one frame
        Jacobian; the last state's result is kept per thread, so the chain
        and the solve of one law evaluation share it.
        """
        key = x.tobytes()
        local = self._local
        if getattr(local, "key", None) == key:
            return local.kinematics
        pin, model, data = self._pin, self.pin_model, self._data()
        fid, world = self._frame_id, self._world
        q, v = self._split(x)
        pin.forwardKinematics(model, data, q, v, self._zero)
        position = pin.updateFramePlacement(model, data, fid).translation.copy()
        velocity = pin.getFrameVelocity(model, data, fid, world).linear
        bias = pin.getFrameClassicalAcceleration(model, data, fid, world).linear
        J = pin.computeFrameJacobian(model, data, q, fid, world)[:3]
        kinematics = _FrameKinematics(q.copy(), v.copy(), position, velocity, bias, J)
        local.key, local.kinematics = key, kinematics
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

    # -- public evaluation ----------------------------------------------------
    def dynamics(self, x, u) -> np.ndarray:
        """The right-hand side ``dx/dt = f(x) + G(x) u`` (Pinocchio's ABA).

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.
        u : array_like
            Joint torques, one per joint.

        Returns
        -------
        numpy.ndarray
            ``[dq/dt, dv/dt]``.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For a wrong length or a non-finite entry.

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> x = arm.state([0, -1, 1, 0, 0, 0])
        >>> hold = arm.inverse_dynamics(x, np.zeros(6))  # gravity torque
        >>> bool(np.allclose(arm.dynamics(x, hold), 0, atol=1e-9))
        True
        """
        state = self._check_state(x)
        torque = self._check_vector(u, "u", self.nv)
        return self._rhs(state, torque)

    def output(self, x) -> np.ndarray:
        """The outputs ``y = h(x)``: joint positions or the frame's world position.

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> arm.output(arm.state()).round(4)
        array([ 0.8173,  0.1914, -0.0055])
        """
        return self._output(self._check_state(x))

    def mass_matrix(self, x) -> np.ndarray:
        """The joint-space inertia matrix ``M(q)`` (Pinocchio's CRBA).

        Parameters
        ----------
        x : array_like
            State ``[q, v]`` (``v`` is not used).

        Returns
        -------
        numpy.ndarray
            ``nv x nv``, symmetric positive definite.

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> M = arm.mass_matrix(arm.state([0, -1, 1, 0, 1, 0]))
        >>> bool(np.all(np.linalg.eigvalsh(M) > 0))
        True
        """
        pin = self._pin
        q, _ = self._split(self._check_state(x))
        M = pin.crba(self.pin_model, self._data(), q)
        return np.triu(M) + np.triu(M, 1).T

    def gravity_torque(self, x) -> np.ndarray:
        """The torque ``g(q)`` that holds the arm still against gravity (RNEA).

        Parameters
        ----------
        x : array_like
            State ``[q, v]`` (``v`` is not used).

        Returns
        -------
        numpy.ndarray
            One torque per joint.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> arm.gravity_torque(arm.state()).round(3)[:3]
        array([  0.   , -59.171, -15.684])
        """
        pin = self._pin
        q, _ = self._split(self._check_state(x))
        return pin.computeGeneralizedGravity(self.pin_model, self._data(), q).copy()

    def chain(self, x) -> np.ndarray:
        """The outputs and their rates at a state: ``[y, dy/dt]``, ``p x 2``.

        The first two terms of :meth:`design_terms`, without the drift and
        the decoupling matrix (cheaper: forward kinematics and ``J v`` only).

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.

        Returns
        -------
        numpy.ndarray

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> x = arm.state([0, -1, 1, 0, 1, 0], [0.1] * 6)
        >>> bool(np.array_equal(arm.chain(x), arm.design_terms(x).chain))
        True
        """
        return np.column_stack(self._chain(self._check_state(x)))

    def design_terms(self, x) -> DesignTerms:
        """The chain, drift and decoupling matrix at a state (see :class:`DesignTerms`).

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.

        Returns
        -------
        DesignTerms

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> terms = arm.design_terms(arm.state([0, -1, 1, 0, 1, 0]))
        >>> terms.chain.shape, terms.drift.shape, terms.decoupling.shape
        ((3, 2), (3,), (3, 6))
        """
        return self._terms(self._check_state(x))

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

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.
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
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> x = arm.state([0, -1, 1, 0, 1, 0], [0.1] * 6)
        >>> terms = arm.design_terms(x)
        >>> for how in ("acceleration", "torque"):
        ...     u = arm.inverse_dynamics(x, [0.5, 0.0, -0.2], redundancy=how)
        ...     print(np.allclose(terms.drift + terms.decoupling @ u, [0.5, 0, -0.2]))
        True
        True
        """
        state = self._check_state(x)
        wanted = self._check_vector(acceleration, "acceleration", self.noutputs)
        how = check_choice(redundancy, "redundancy", REDUNDANCY)
        k = check_real(null_damping, "null_damping", low=0.0)
        return self._inverse_dynamics(state, wanted, how, k)

    def conditioning(self, x) -> DecouplingConditioning:
        """Rank, singular values and condition number of ``A`` at a state.

        ``A = M^-1`` (joint outputs: positive definite, full rank at every
        state) or ``J M^-1`` (a frame: rank drops exactly where the frame
        Jacobian ``J`` does, at the arm's kinematic singularities). The
        verdict is numeric, at this state only.

        Parameters
        ----------
        x : array_like
            State ``[q, v]``.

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
        A = minv if self._frame_id is None else self._kinematics(state).jacobian @ minv
        sigma = np.linalg.svd(A, compute_uv=False)
        tol = float(sigma[0] * max(A.shape) * np.finfo(float).eps)
        rank = int(np.sum(sigma > tol))
        smallest = float(sigma[-1])
        condition = math.inf if smallest <= tol else float(sigma[0] / smallest)
        what = "M^-1" if self._frame_id is None else f"J M^-1 of frame {self.frame!r}"
        verdict = (
            f"full rank {rank}"
            if rank == min(A.shape)
            else f"rank {rank} < {min(A.shape)}: a kinematic singularity"
        )
        statement = (
            f"numeric, at this state only: the decoupling matrix {what} "
            f"({A.shape[0]} x {A.shape[1]}) has {verdict}, singular values "
            f"{np.array2string(sigma, precision=4)}, condition number {condition:.4g} "
            f"(rank tolerance {tol:.3g})"
        )
        return DecouplingConditioning(rank, sigma, condition, tol, statement)

    # -- the design core's interface -----------------------------------------
    def lie(self, i: int, k: int):
        """``x -> L_f^k h_i(x)`` for ``k = 0, 1, 2`` (see :meth:`Model.lie
        <zdcontrol.model.base.Model.lie>`): ``y_i``, ``dy_i/dt``, the drift.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order (every output has degree 2).

        Returns
        -------
        callable
        """
        self._check_term(i, k, 2)
        if k == 2:
            return lambda x: float(self._terms(_float(x)).drift[i])
        return lambda x: float(self._chain(_float(x))[k][i])

    def lie_coupling(self, i: int, k: int):
        """``x -> L_G L_f^k h_i(x)``: zero for ``k = 0``, row ``i`` of ``A`` for 1.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order ``k < 2``.

        Returns
        -------
        callable
            ``x -> array (m,)``.
        """
        self._check_term(i, k, 1)
        if k == 0:
            return lambda x: np.zeros(self.nv)
        return lambda x: self._terms(_float(x)).decoupling[i].copy()

    def output_function(self, i: int):
        """``x -> h_i(x)``: a joint position or a frame coordinate.

        Parameters
        ----------
        i : int
            The output, from 0.

        Returns
        -------
        callable
        """
        self._check_term(i, 0, 0)
        return lambda x: float(self._output(_float(x))[i])

    def _check_term(self, i, k, top: int) -> None:
        for value, what, bound in ((i, "i", self.noutputs - 1), (k, "k", top)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise ArgumentTypeError(f"{what} must be an int, got {value!r}")
            if not 0 <= value <= bound:
                raise ArgumentError(
                    f"{what} = {value} is outside 0..{bound} for {self.name} "
                    "(outputs from 0; every output has relative degree 2)"
                )

    def design_values(self, x, degrees):
        """Every design term at one state in one Pinocchio pass.

        Parameters
        ----------
        x : numpy.ndarray
            The state ``[q, v]``.
        degrees : tuple of int
            The relative degrees (2 for every output).

        Returns
        -------
        outputs, chains, drift, A
            As :meth:`Model.design_values
            <zdcontrol.model.base.Model.design_values>`; ``A`` is a
            :class:`~zdcontrol.model.robot_design.RobotDecoupling` (numpy
            reads it as the matrix).

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> y, chains, drift, A = arm.design_values(arm.state([0, -1, 1, 0, 1, 0]),
        ...                                         (2, 2, 2))
        >>> y.shape, len(chains), np.asarray(A).shape
        ((3,), 3, (3, 6))
        """
        state = _float(x)
        terms = self._terms(state)
        chain = terms.chain
        A = RobotDecoupling(terms.decoupling, state, terms.drift)
        return chain[:, 0], tuple(chain), terms.drift, A

    def algebra(self) -> RobotAlgebra:
        """The algebra of the laws: the exact solve is the inverse dynamics.

        Returns
        -------
        RobotAlgebra
        """
        return RobotAlgebra(self)

    def exact_torque(self, x, acceleration) -> np.ndarray:
        """The torque of the laws' exact solve: :meth:`inverse_dynamics` unchecked.

        Joint outputs the computed torque; a frame the minimum-norm joint
        acceleration with the self-motion damped at the rate
        :attr:`null_damping` (``redundancy="acceleration"``).

        Parameters
        ----------
        x : numpy.ndarray
            The state (float, not checked).
        acceleration : numpy.ndarray
            The wanted ``d2y/dt2``.

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        SingularityError
            At a kinematic singularity (``t`` NaN).
        """
        return self._inverse_dynamics(
            x, acceleration, "acceleration", self.null_damping
        )

    def sample_states(self, count: int = 16) -> np.ndarray:
        """Seeded configurations within the joint limits (in ``[-pi, pi]``), at rest.

        Parameters
        ----------
        count : int, default 16

        Returns
        -------
        numpy.ndarray
            Shape ``(count, nq + nv)``.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.from_urdf(zd.plants.example_urdf("ur5")).sample_states(2).shape
        (2, 12)
        """
        return np.array(self._sample_states(count))

    def decoupling_case(self) -> tuple[int, str] | None:
        """The Case from the physics (see :mod:`zdcontrol.model.robot_design`).

        Returns
        -------
        tuple of (int, str) or None
        """
        return decoupling_case(self)

    def vector_relative_degree(self) -> VectorRelativeDegree:
        """The structure: degree 2 per output, ``A`` numeric.

        Returns
        -------
        VectorRelativeDegree

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> vrd = arm.vector_relative_degree()
        >>> vrd.degrees, vrd.rank, vrd.case
        ((2, 2, 2), 3, 2)
        """
        return vector_relative_degree(self)

    def path_reach(self, times, points, *, tol: float = 1e-6, seeds: int = 8):
        """How far a sampled path is from the frame's workspace.

        See :func:`~zdcontrol.model.robot_reach.path_reach` (numeric: bounded
        inverse kinematics from seeded starts).

        Parameters
        ----------
        times : array_like
            Sampled times.
        points : array_like
            ``3 x len(times)`` positions (m).
        tol : float, default 1e-6
            Distance (m) above which a point is out of reach.
        seeds : int, default 8
            Seeded starting configurations.

        Returns
        -------
        PathReach

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> far = np.array([[0.5, 2.0], [0.0, 0.0], [0.3, 0.3]])
        >>> arm.path_reach([0.0, 1.0], far).infeasible_intervals
        [(1.0, 1.0)]
        """
        return path_reach(self, times, points, tol=tol, seeds=seeds)

    def check_path(
        self, times, points, *, tol: float = 1e-6, seeds: int = 8
    ) -> PathReach:
        """Check that the frame can reach a sampled path (see :meth:`path_reach`).

        Parameters
        ----------
        times, points, tol, seeds
            As :meth:`path_reach`.

        Returns
        -------
        PathReach

        Raises
        ------
        InfeasiblePathError
            At the first sampled time out of reach.
        """
        return check_path(self, times, points, tol=tol, seeds=seeds)

    # -- linearization --------------------------------------------------------
    def jacobians(
        self, xeq=None, ueq=None, params=None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact Jacobians ``(A, B, C)`` at an operating point (ABA derivatives).

        In the tangent coordinates ``(delta theta, delta v)`` (``2 nv``
        states): the state itself when every joint is revolute or prismatic,
        the joint angles instead of the ``(cos, sin)`` pairs otherwise.

        Parameters
        ----------
        xeq : array_like, optional
            The state (default ``model.state()``: zero positions, at rest).
        ueq : array_like, optional
            The torques (default the torque that holds ``xeq`` with zero
            acceleration, ``RNEA(q, v, 0) + D v``: an equilibrium when ``v = 0``).
        params : mapping of str to float, optional
            ``{"payload": mass}``: the Jacobians of the arm carrying that
            payload (see :meth:`with_params`).

        Returns
        -------
        A, B, C : numpy.ndarray
            ``2nv x 2nv``, ``2nv x nv``, ``p x 2nv``.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> A, B, C = arm.jacobians(arm.state([0, -1, 1, 0, 1, 0]))
        >>> A.shape, B.shape, C.shape
        ((12, 12), (12, 6), (6, 12))
        """
        if params:
            return self.with_params(params).jacobians(xeq, ueq)
        pin = self._pin
        x = self.state() if xeq is None else self._check_state(xeq, "xeq")
        q, v = self._split(x)
        model, data = self.pin_model, self._data()
        if ueq is None:
            u = pin.rnea(model, data, q, v, np.zeros(self.nv)) + self._damping * v
        else:
            u = self._check_vector(ueq, "ueq", self.nv)
        dq, dv, minv = pin.computeABADerivatives(
            model, data, q, v, u - self._damping * v
        )
        minv = np.triu(minv) + np.triu(minv, 1).T
        n = self.nv
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = dq
        A[n:, n:] = dv - minv * self._damping
        B = np.vstack([np.zeros((n, n)), minv])
        out = np.eye(n) if self._frame_id is None else self._kinematics(x).jacobian
        C = np.hstack([out, np.zeros((out.shape[0], n))])
        return A, B, C

    def linearize(
        self, xeq=None, ueq=None, *, name: str | None = None
    ) -> ct.StateSpace:
        """The linearized plant as a named ``control.StateSpace``.

        Parameters
        ----------
        xeq, ueq : array_like, optional
            The operating point, as in :meth:`jacobians`.
        name : str, optional
            System name (default ``"<model name>_linearized"``).

        Returns
        -------
        control.StateSpace
            States named after the joint coordinates (the joint identifier for
            a continuous joint's angle), the model's inputs and outputs.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> sys = arm.linearize(arm.state([0, -1, 1, 0, 1, 0]))
        >>> sys.nstates, sys.input_labels[0]
        (12, 'tau_shoulder_pan_joint')
        """
        A, B, C = self.jacobians(xeq, ueq)
        positions = [
            name_.removesuffix("_cos")
            for name_ in self._names.positions
            if not name_.endswith("_sin")
        ]
        return ct.ss(
            A,
            B,
            C,
            np.zeros((C.shape[0], self.nv)),
            states=[*positions, *self._names.velocities],
            inputs=list(self.inputs),
            outputs=list(self.output_names),
            name=name or f"{self.name}_linearized",
        )

    # -- blocks ---------------------------------------------------------------
    def to_iosys(self, params=None, name: str | None = None) -> ct.NonlinearIOSystem:
        """The plant as a python-control nonlinear I/O system.

        Its update and output functions call Pinocchio (ABA, forward
        kinematics); it works in ``control.interconnect`` and
        ``control.input_output_response``.

        Parameters
        ----------
        params : mapping of str to float, optional
            ``{"payload": mass}``: the block of the arm carrying that payload
            (see :meth:`with_params`); the model itself is unchanged.
        name : str, optional
            Block name (default the model name).

        Returns
        -------
        control.NonlinearIOSystem
            States :attr:`state_names`, inputs :attr:`inputs`, outputs the
            model outputs (``y1 ..``) followed by the states.

        Examples
        --------
        >>> import control as ct, numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> block = arm.to_iosys()
        >>> x0 = arm.state([0, -1, 1, 0, 1, 0])
        >>> u = arm.inverse_dynamics(x0, np.zeros(6))[:, None] * np.ones((1, 3))
        >>> resp = ct.input_output_response(block, [0, 0.5, 1], u, x0)
        >>> bool(np.allclose(resp.states[:, -1], x0, atol=1e-8))
        True
        """
        if name is not None and not isinstance(name, str):
            raise ArgumentTypeError(f"name must be a str, got {type(name).__name__}")
        if params:
            return self.with_params(params).to_iosys(name=name or self.name)

        def update(t, x, u, params):
            return self._rhs(x, u)

        def output(t, x, u, params):
            return np.concatenate([self._output(x), x])

        return ct.NonlinearIOSystem(
            update,
            output,
            inputs=list(self.inputs),
            outputs=[*self.output_names, *self.state_names],
            states=list(self.state_names),
            name=name or self.name,
        )

    # -- pickling and display -------------------------------------------------
    def __reduce__(self):
        return (
            _rebuild,
            (
                self.description.text,
                self.description.source,
                self.description.options(),
                self.frame,
                self.name,
                self.null_damping,
                self.payload_frame,
                self.param_values[PAYLOAD.name],
            ),
        )

    def __repr__(self) -> str:
        output = "joint positions" if self.frame is None else f"frame {self.frame!r}"
        mass = self.param_values[PAYLOAD.name]
        carried = f", payload={mass:g} kg at {self.payload_frame!r}" if mass else ""
        return (
            f"RobotModel(name={self.name!r}, joints={list(self.joints)}, "
            f"nq={self.nq}, nv={self.nv}, output={output}{carried})"
        )


def _float(x) -> np.ndarray:
    return np.asarray(x, dtype=float).ravel()


def _carrying(model, fid: int, mass: float):
    """A copy of a Pinocchio model whose link at frame ``fid`` carries a point
    mass at the frame's origin (Pinocchio's spatial inertias add)."""
    pin = pinocchio()
    frame = model.frames[fid]
    loaded = model.copy()
    point = pin.Inertia(mass, frame.placement.translation.copy(), np.zeros((3, 3)))
    loaded.inertias[frame.parentJoint] = loaded.inertias[frame.parentJoint] + point
    return loaded


def _given(limits) -> np.ndarray:
    values = np.array(limits, dtype=float)
    values[values == 0] = np.inf
    return values


def _rebuild(
    text: str,
    source: str,
    options: dict,
    frame,
    name,
    null_damping: float,
    payload_frame: str,
    payload: float,
) -> RobotModel:
    with warnings.catch_warnings():  # warned when the model was first built
        warnings.simplefilter("ignore", ModelWarning)
        description = describe_robot(text, source, **options)
    return RobotModel(
        description,
        frame=frame,
        name=name,
        null_damping=null_damping,
        payload_frame=payload_frame,
        payload=payload,
    )
