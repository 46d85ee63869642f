"""Robot arms from their URDF: numeric (Pinocchio) and symbolic (sympy) models.

- :func:`from_urdf`: a :class:`~zdcontrol.model.robot.RobotModel`, evaluated
  by Pinocchio (any serial arm: UR5, Panda, Kinova...).
- :func:`symbolic_from_urdf`: an :class:`~zdcontrol.AffineSystem` of a small
  chain (``M, C, g`` derived in sympy), rigid or with Spong's flexible joints.
- :func:`example_urdf`: the path of a URDF shipped by example-robot-data.

Both need the ``robots`` extra (``pip install 'zdcontrol[robots]'``: Pinocchio
and example-robot-data); Pinocchio is imported on first use.
"""

from __future__ import annotations

import importlib.metadata
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from ..exceptions import ArgumentError, ArgumentTypeError, MissingDependencyError
from ..model.affine import AffineSystem
from ..model.robot import RobotModel
from ..model.urdf_source import describe_robot, near_names, read_urdf
from ..model.urdf_symbolic import symbolic_robot

__all__ = ["EXAMPLE_URDFS", "example_urdf", "from_urdf", "symbolic_from_urdf"]

#: Short names of example-robot-data's fixed-base arms, and their files under
#: its ``robots`` directory.
EXAMPLE_URDFS: dict[str, str] = {
    "double_pendulum": "double_pendulum_description/urdf/double_pendulum.urdf",
    "kinova": "kinova_description/robots/kinova.urdf",
    "panda": "panda_description/urdf/panda.urdf",
    "so100": "so_arm_description/urdf/so100.urdf",
    "ur3": "ur_description/urdf/ur3_robot.urdf",
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "ur10": "ur_description/urdf/ur10_robot.urdf",
    "xarm7": "xarm_description/urdf/xarm7.urdf",
    "z1": "z1_description/urdf/z1.urdf",
}

_MARKER = "share/example-robot-data/package.xml"


def _robots_directory() -> Path:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise MissingDependencyError(
            "the example robots need example-robot-data, which is not installed: "
            "pip install 'zdcontrol[robots]' (the packages pin and "
            "example-robot-data)"
        ) from exc
    for file in dist.files or ():
        if str(file).replace("\\", "/").endswith(_MARKER):
            return Path(str(dist.locate_file(file))).parent / "robots"
    raise MissingDependencyError(
        f"example-robot-data {dist.version} is installed but lists no {_MARKER} "
        "(its files are not where the package index's wheel puts them); "
        "reinstall it with pip install --force-reinstall example-robot-data"
    )


def example_urdf(name: str) -> Path:
    """The path of a URDF of example-robot-data.

    Parameters
    ----------
    name : str
        A short name of :data:`EXAMPLE_URDFS` (``"ur5"``, ``"panda"``,
        ``"kinova"``...), or a path relative to example-robot-data's
        ``robots`` directory (``"solo_description/robots/solo12.urdf"``).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    MissingDependencyError
        If example-robot-data is not installed (the message names the
        ``robots`` extra).
    ArgumentError
        For an unknown name (the nearest are listed) or a path outside the
        ``robots`` directory.

    Examples
    --------
    >>> example_urdf("ur5").name
    'ur5_robot.urdf'
    """
    if not isinstance(name, str):
        raise ArgumentTypeError(
            f"name must be a robot name (str), got {type(name).__name__} {name!r}"
        )
    root = _robots_directory()
    if name in EXAMPLE_URDFS:
        return root / EXAMPLE_URDFS[name]
    if "/" in name:
        path = (root / name).resolve()
        if root.resolve() in path.parents and path.is_file():
            return path
        raise ArgumentError(
            f"{name!r} is not a file under example-robot-data's robots directory; "
            "give a path such as 'ur_description/urdf/ur5_robot.urdf'"
        )
    raise ArgumentError(
        f"unknown example robot {name!r}; "
        + near_names(name, sorted(EXAMPLE_URDFS), "example robots")
        + ", or give a path relative to example-robot-data's robots directory"
    )


def from_urdf(
    path: str | os.PathLike,
    *,
    frame: str | None = None,
    joints: Sequence[str] | None = None,
    lock_positions: Mapping[str, float] | None = None,
    gravity=None,
    damping=None,
    name: str | None = None,
    null_damping: float = 1.0,
    payload_frame: str | None = None,
    payload: float = 0.0,
) -> RobotModel:
    """A robot arm from its URDF, evaluated numerically by Pinocchio.

    The model is ``M(q) dv/dt + C(q, v) v + g(q) + D v = u`` for the serial
    chain of the kept joints (the other joints locked), with Pinocchio's
    algorithms for every term (:mod:`zdcontrol.model.robot` states the model,
    its state ``[q, v]`` and its signal names). The URDF's joint limits are
    kept (:attr:`~RobotModel.position_limits`,
    :attr:`~RobotModel.velocity_limits`) and its effort limits are the
    input saturation (:attr:`~RobotModel.torque_limits`).

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file (:func:`example_urdf` gives those of
        example-robot-data).
    frame : str, optional
        The output is the world position of this frame (a link or joint name
        of the URDF; 3 outputs); default the joint positions (one output per
        joint).
    joints : sequence of str, optional
        The joints to keep, each driven by its own torque; every other
        movable joint is locked. Default: every movable joint. The kept joints
        must form one serial chain of revolute, continuous and prismatic
        joints, none of them mimic (``<mimic>``) or passive (no
        ``<transmission>`` drives it while the URDF declares some).
    lock_positions : mapping of str to float, optional
        Where a locked joint is held (rad or m); default 0, or the nearest
        limit when 0 is outside the joint's limits.
    gravity : array_like of 3 floats, optional
        Gravity in the world frame (m/s^2); default ``[0, 0, -9.81]``.
    damping : array_like, optional
        Viscous damping per kept joint (>= 0); default the URDF's
        ``<dynamics damping>`` (0 where none).
    name : str, optional
        Model name; default the URDF's robot name.
    null_damping : float, default 1.0
        ``k >= 0`` (1/s): the ZD laws of a frame output damp the self-motion
        of a redundant arm (the joint motions that do not move the frame, its
        zero dynamics) at this rate (see
        :meth:`~zdcontrol.model.robot.RobotModel.exact_torque`).
    payload_frame : str, optional
        The frame at whose origin the payload sits (a point mass added to
        the link that carries it, e.g. the flange); default the output
        frame, or for joint outputs the child link of the last kept joint.
    payload : float, default 0.0
        The payload's mass (kg): the model's parameter ``payload``, which a
        plant may override (``plant_params={"payload": 1.0}`` of a
        :class:`~zdcontrol.Scenario`, ``to_iosys(params=...)``) while its
        controllers keep the model's value.

    Returns
    -------
    RobotModel

    Raises
    ------
    MissingDependencyError
        If Pinocchio is not installed (the message names the ``robots``
        extra).
    ArgumentError, ArgumentTypeError
        For a missing file, an unknown joint or frame name (the nearest names
        are listed), a bad ``gravity``, ``damping``, ``lock_positions`` or
        ``payload``, a ``payload_frame`` on the fixed base.
    ModelError
        For a malformed URDF, a floating-base or branching robot, a mimic or
        a passive joint.
    RelativeDegreeError
        If ``frame`` does not move with the kept joints.

    Warns
    -----
    ModelWarning
        If a kept joint has Coulomb friction in the URDF (left out).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm_joints = [f"panda_joint{k}" for k in range(1, 8)]
    >>> panda = zd.plants.from_urdf(zd.plants.example_urdf("panda"),
    ...                             joints=arm_joints, frame="panda_hand_tcp")
    >>> panda.nstates, panda.ninputs, panda.noutputs
    (14, 7, 3)
    >>> panda.torque_limits
    array([87., 87., 87., 87., 12., 12., 12.])
    """
    description = _described(path, name, joints, lock_positions, gravity, damping)
    return RobotModel(
        description,
        frame=frame,
        name=name,
        null_damping=null_damping,
        payload_frame=payload_frame,
        payload=payload,
    )


def _described(path, name, joints, lock_positions, gravity, damping):
    text = read_urdf(path)
    if name is not None and not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a str, got {type(name).__name__}")
    return describe_robot(
        text,
        str(path),
        joints=joints,
        lock_positions=lock_positions,
        gravity=gravity,
        damping=damping,
    )


def symbolic_from_urdf(
    path: str | os.PathLike,
    *,
    frame: str | None = None,
    joints: Sequence[str] | None = None,
    lock_positions: Mapping[str, float] | None = None,
    gravity=None,
    damping=None,
    stiffness=None,
    motor_inertia=None,
    name: str | None = None,
) -> AffineSystem:
    """A small URDF chain as a symbolic :class:`~zdcontrol.AffineSystem`.

    ``M(q)``, ``C(q, dq)`` and ``g(q)`` are derived in sympy from the joint
    axes, origins and link inertias of Pinocchio's parsed model
    (:mod:`zdcontrol.model.urdf_symbolic` gives the derivation), so the whole
    symbolic toolkit applies: relative degrees, Case I/II and DBZ sets, zero
    dynamics, the fused backends, C export. The model is the one of
    :func:`from_urdf` with one difference: a continuous joint is one angle
    state here. Chains of up to 4 rigid or 3 flexible joints are accepted:
    the expressions grow fast with the chain (UR5's first 3, 4, 5, 6 joints:
    ``f`` and ``G`` of about 5e3, 6e4, 9e4, 7e5 operations, built in 3, 8,
    10, 200 s on a 2-core machine); longer rigid chains go through the
    numeric :func:`from_urdf`. Flexible joints exist on this route only: their
    relative degree 4 differentiates the accelerations twice more, and a
    numeric design would need the second derivatives of the forward dynamics,
    which Pinocchio does not provide.

    Flexible joints (Spong's model, when ``stiffness`` and ``motor_inertia``
    are given): each joint is a spring of stiffness ``k_j`` between the link
    and a motor of inertia ``B_j``; states ``q, dq, q_m, dq_m`` (link and motor
    angles, see :mod:`zdcontrol.model.robot_names`), inputs the motor
    torques, relative degree 4 per joint output; ``k_j`` and ``B_j`` are
    parameters of the model with the given values.

    Parameters
    ----------
    path : str or os.PathLike
        The URDF file.
    frame, joints, lock_positions, gravity, damping, name
        As for :func:`from_urdf`.
    stiffness : array_like, optional
        Joint stiffnesses ``k_j > 0`` (N m/rad), one per kept joint.
    motor_inertia : array_like, optional
        Motor inertias ``B_j > 0`` (kg m^2), one per kept joint.

    Returns
    -------
    AffineSystem

    Raises
    ------
    MissingDependencyError
        If Pinocchio is not installed (the ``robots`` extra).
    ArgumentError, ArgumentTypeError
        As for :func:`from_urdf`; also for ``stiffness`` or ``motor_inertia``
        of the wrong length, not positive, or only one of them given, and for
        a chain longer than the symbolic route takes.
    ModelError, RelativeDegreeError
        As for :func:`from_urdf`.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> path = zd.plants.example_urdf("ur5")
    >>> arm = zd.plants.symbolic_from_urdf(
    ...     path, joints=["shoulder_lift_joint", "elbow_joint"])
    >>> arm.state_names
    ['shoulder_lift_joint', 'elbow_joint', 'dshoulder_lift_joint', 'delbow_joint']
    >>> arm.vector_relative_degree().degrees
    (2, 2)
    """
    description = _described(path, name, joints, lock_positions, gravity, damping)
    return symbolic_robot(
        description,
        frame=frame,
        stiffness=stiffness,
        motor_inertia=motor_inertia,
        name=name,
    )
