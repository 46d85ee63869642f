"""Signal names of the robot models, made from the URDF's joint names.

A URDF joint name may hold any character (``base_link-base_fixed_joint``,
``joint 1``, ``2nd``); the models name their states and inputs after it, so
it becomes a Python identifier first (:func:`joint_identifier`). The names
are then

- rigid arm: position ``<id>`` (a continuous joint, stored as ``(cos, sin)``
  by the numeric model, gives ``<id>_cos, <id>_sin``), velocity ``d<id>``,
  torque ``tau_<id>``;
- flexible joints (Spong's model): link angle ``<id>``, link rate ``d<id>``,
  motor angle ``<id>_m``, motor rate ``d<id>_m``, motor torque ``u_<id>``,
  stiffness ``k_<id>``, motor inertia ``B_<id>``.

When these names are not distinct or collide with the output names, the
numbered names of the hand-written arms serve instead (``q1, dq1, tau1``;
``th1, dth1, u1, k1, B1``), for every joint at once.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Sequence
from dataclasses import dataclass

from ..symbolic.parsing import RESERVED_NAMES
from .arguments import indexed_names

__all__ = ["RobotNames", "joint_identifier", "robot_names"]

#: Longest identifier made from a joint name (longer ones are numbered).
MAX_IDENTIFIER = 60


def joint_identifier(name: str) -> str:
    """A Python identifier made from a URDF joint name.

    Every character other than a letter, a digit or ``_`` becomes ``_``; a
    name that then starts with a digit or ``_``, or is a Python keyword or a
    reserved name of the expressions (``t``, ``sin``, ``pi``...), gets the
    prefix ``j``.

    Parameters
    ----------
    name : str
        The joint name of the URDF.

    Returns
    -------
    str

    Examples
    --------
    >>> joint_identifier("shoulder_pan_joint"), joint_identifier("base-link 2")
    ('shoulder_pan_joint', 'base_link_2')
    >>> joint_identifier("2nd"), joint_identifier("lambda"), joint_identifier("t")
    ('j2nd', 'jlambda', 'jt')
    """
    ident = re.sub(r"\W", "_", name, flags=re.ASCII)
    if (
        not ident
        or not ident[0].isalpha()
        or keyword.iskeyword(ident)
        or ident in RESERVED_NAMES
    ):
        ident = "j" + ident
    return ident


@dataclass(frozen=True)
class RobotNames:
    """The signal and parameter names of a robot model.

    Parameters
    ----------
    positions : tuple of str
        One per entry of the configuration (two for a continuous joint in
        the numeric model).
    velocities : tuple of str
        One per joint.
    inputs : tuple of str
        One per joint (torques or, for flexible joints, motor torques).
    motor_positions, motor_velocities : tuple of str
        Flexible joints only (empty otherwise).
    stiffness, motor_inertia : tuple of str
        Parameter names of the flexible joints (empty otherwise).
    numbered : bool
        True when the joint names did not give distinct names and the
        numbered names serve instead.

    Examples
    --------
    >>> names = robot_names(["hip"], [False], 1, flexible=True)
    >>> names.states, names.inputs, names.stiffness
    (('hip', 'dhip', 'hip_m', 'dhip_m'), ('u_hip',), ('k_hip',))
    """

    positions: tuple[str, ...]
    velocities: tuple[str, ...]
    inputs: tuple[str, ...]
    motor_positions: tuple[str, ...] = ()
    motor_velocities: tuple[str, ...] = ()
    stiffness: tuple[str, ...] = ()
    motor_inertia: tuple[str, ...] = ()
    numbered: bool = False

    @property
    def states(self) -> tuple[str, ...]:
        """Every state name, in the state order."""
        return (
            self.positions
            + self.velocities
            + self.motor_positions
            + self.motor_velocities
        )

    def _all(self) -> tuple[str, ...]:
        return self.states + self.inputs + self.stiffness + self.motor_inertia


def _named(
    idents: Sequence[str], continuous: Sequence[bool], flexible: bool
) -> RobotNames:
    positions: list[str] = []
    for ident, cont in zip(idents, continuous, strict=True):
        positions += [f"{ident}_cos", f"{ident}_sin"] if cont else [ident]
    if not flexible:
        return RobotNames(
            tuple(positions),
            tuple(f"d{i}" for i in idents),
            tuple(f"tau_{i}" for i in idents),
        )
    return RobotNames(
        tuple(positions),
        tuple(f"d{i}" for i in idents),
        tuple(f"u_{i}" for i in idents),
        tuple(f"{i}_m" for i in idents),
        tuple(f"d{i}_m" for i in idents),
        tuple(f"k_{i}" for i in idents),
        tuple(f"B_{i}" for i in idents),
    )


def _numbered(continuous: Sequence[bool], flexible: bool) -> RobotNames:
    n = len(continuous)
    idents = [f"q{j + 1}" for j in range(n)]
    names = _named(idents, continuous, flexible=False)
    if not flexible:
        return RobotNames(
            names.positions,
            names.velocities,
            tuple(f"tau{j + 1}" for j in range(n)),
            numbered=True,
        )
    return RobotNames(
        names.positions,
        names.velocities,
        tuple(f"u{j + 1}" for j in range(n)),
        tuple(f"th{j + 1}" for j in range(n)),
        tuple(f"dth{j + 1}" for j in range(n)),
        tuple(f"k{j + 1}" for j in range(n)),
        tuple(f"B{j + 1}" for j in range(n)),
        numbered=True,
    )


def robot_names(
    joints: Sequence[str],
    continuous: Sequence[bool],
    noutputs: int,
    *,
    flexible: bool = False,
) -> RobotNames:
    """The names of a robot model's states, inputs and parameters.

    Parameters
    ----------
    joints : sequence of str
        The URDF names of the model's joints, in order.
    continuous : sequence of bool
        Per joint, whether its configuration is a ``(cos, sin)`` pair.
    noutputs : int
        Number of outputs (their names ``y`` or ``y1 ..`` must stay free).
    flexible : bool, default False
        Name the motor states and parameters of Spong's flexible joints too.

    Returns
    -------
    RobotNames

    Examples
    --------
    >>> names = robot_names(["shoulder", "elbow"], [False, True], 3)
    >>> names.states
    ('shoulder', 'elbow_cos', 'elbow_sin', 'dshoulder', 'delbow')
    >>> names.inputs
    ('tau_shoulder', 'tau_elbow')

    Names that would collide (``a`` has the rate ``da``, a joint named
    ``da`` too) make every name numbered:

    >>> robot_names(["a", "da"], [False, False], 2).states
    ('q1', 'q2', 'dq1', 'dq2')
    """
    idents = [joint_identifier(j) for j in joints]
    names = _named(idents, continuous, flexible)
    every = names._all() + indexed_names("y", noutputs)
    too_long = any(len(i) > MAX_IDENTIFIER for i in idents)
    if too_long or len(set(every)) != len(every):
        return _numbered(continuous, flexible)
    return names
