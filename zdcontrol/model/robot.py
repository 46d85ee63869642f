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

The class is built in layers, one module each: its coordinates
(:mod:`~zdcontrol.model.robot_coordinates`), its Pinocchio evaluations
(:mod:`~zdcontrol.model.robot_dynamics`), what the design core reads of it
(:mod:`~zdcontrol.model.robot_design`) and the records they return
(:mod:`~zdcontrol.model.robot_records`), its linearization
(:mod:`~zdcontrol.model.robot_linearization`); this module holds the model
itself: its construction from a URDF description, frames and payload,
python-control block and pickling.
"""

from __future__ import annotations

import threading
import warnings

import control as ct
import numpy as np
import sympy as sp

from ..base.validation import (
    check_real,
    override_values,
)
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ModelWarning,
    RelativeDegreeError,
)
from .arguments import indexed_names
from .base import Model
from .robot_coordinates import RobotCoordinates
from .robot_design import RobotDesignInterface
from .robot_dynamics import REDUNDANCY, PinocchioDynamics
from .robot_linearization import RobotLinearization
from .robot_names import robot_names
from .robot_records import DecouplingConditioning, DesignTerms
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


#: A frame whose Jacobian stays below this (m per rad) at every sampled
#: configuration does not move with the joints.
_FIXED_FRAME_TOL = 1e-12


class RobotModel(
    RobotDesignInterface, RobotLinearization, PinocchioDynamics, RobotCoordinates, Model
):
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
        self.output_names = indexed_names("y", p)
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
    def wrapped_outputs(self) -> tuple[bool, ...]:
        """Per output, whether its error wraps modulo ``2 pi``.

        True for the angle of a continuous joint (read with ``atan2`` from
        its ``(cos, sin)`` pair, so it lives in ``[-pi, pi]``): its error is
        the wrapped difference (:meth:`~zdcontrol.model.base.Model.output_error`),
        so that a path through ``+-pi`` is tracked the short way round.
        False for revolute and prismatic joints and for frame coordinates.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.from_urdf(zd.plants.example_urdf("kinova")).wrapped_outputs
        (True, False, False, True, False, True)
        """
        if self._frame_id is not None:
            return (False,) * self.noutputs
        return tuple(bool(c) for c in self.description.continuous)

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

    # -- frames ---------------------------------------------------------------
    def _named_frame(self, frame, what: str) -> int:
        """The id of the frame named ``frame`` (the argument ``what``)."""
        if not isinstance(frame, str):
            raise ArgumentTypeError(
                f"{what} must be a frame name (str), got "
                f"{type(frame).__name__} {frame!r}"
            )
        names = [f.name for f in self.pin_model.frames]
        if frame not in names:
            raise ArgumentError(
                f"{self.description.source!r} has no frame {frame!r} ({what}); "
                + near_names(frame, names, "frames")
                + " (links and joints of the URDF are frames)"
            )
        return int(self.pin_model.getFrameId(frame))

    def _find_frame(self, frame) -> int:
        fid = self._named_frame(frame, "frame")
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
        fid = self._named_frame(frame, "payload_frame")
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
            self._check_plant_state(x)
            return self._rhs(x, u)

        def output(t, x, u, params):
            self._check_plant_state(x)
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
        settings = {
            "frame": self.frame,
            "name": self.name,
            "null_damping": self.null_damping,
            "payload_frame": self.payload_frame,
            "payload": self.param_values[PAYLOAD.name],
        }
        description = self.description
        return (
            _rebuild,
            (description.text, description.source, description.options(), settings),
        )

    def __repr__(self) -> str:
        output = "joint positions" if self.frame is None else f"frame {self.frame!r}"
        mass = self.param_values[PAYLOAD.name]
        carried = f", payload={mass:g} kg at {self.payload_frame!r}" if mass else ""
        return (
            f"RobotModel(name={self.name!r}, joints={list(self.joints)}, "
            f"nq={self.nq}, nv={self.nv}, output={output}{carried})"
        )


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


def _rebuild(text: str, source: str, options: dict, settings: dict) -> RobotModel:
    """The model pickled: its description's ``options`` and its own ``settings``
    (the keyword arguments of :class:`RobotModel`)."""
    with warnings.catch_warnings():  # warned when the model was first built
        warnings.simplefilter("ignore", ModelWarning)
        description = describe_robot(text, source, **options)
    return RobotModel(description, **settings)
