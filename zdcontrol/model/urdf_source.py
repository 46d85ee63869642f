"""A URDF read, checked and reduced to a fixed-base serial chain by Pinocchio.

The robot models (numeric, :mod:`zdcontrol.model.robot`, and symbolic,
:mod:`zdcontrol.model.urdf_symbolic`) are both built from a
:class:`RobotDescription`: the Pinocchio model of the joints they keep (the
other joints locked by Pinocchio's ``buildReducedModel``), the URDF's joint
limits and its viscous damping. Pinocchio is imported on first use only, so
``import zdcontrol`` does not need it.

What a description accepts: revolute, continuous and prismatic joints forming
one serial chain from a fixed base, each driven by its own motor. Refused,
each with a :class:`~zdcontrol.ModelError` that says why and what to do: a
floating or planar joint, a tree of joints (the limbs of a humanoid or a
quadruped, the fingers of a gripper: select one chain with ``joints=``), a
joint that mimics another (a ``<mimic>`` element), a passive joint (when the
URDF declares ``<transmission>`` elements, a joint that none of them drives).
An effort or velocity limit of 0, which URDF authors write when they give
none, is read as no limit.
"""

from __future__ import annotations

import contextlib
import difflib
import math
import os
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..base.validation import (
    check_mapping,
    check_names,
    check_real,
    check_real_array,
)
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    MissingDependencyError,
    ModelError,
    ModelWarning,
)

__all__ = [
    "RobotDescription",
    "describe_robot",
    "near_names",
    "pinocchio",
    "read_urdf",
]

#: Largest URDF file read, in bytes (the arms of example-robot-data are < 100 kB).
MAX_URDF_BYTES = 20_000_000

#: Pinocchio joint models of one degree of freedom that the models support,
#: by kind.
_REVOLUTE = (
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
)
_CONTINUOUS = (
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
)
_PRISMATIC = (
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
)


def pinocchio() -> Any:
    """The ``pinocchio`` module, imported on first use.

    Returns
    -------
    module

    Raises
    ------
    MissingDependencyError
        If Pinocchio (the ``pin`` package) is not installed; the message names
        the ``robots`` extra.

    Examples
    --------
    >>> pinocchio().__name__
    'pinocchio'
    """
    try:
        import pinocchio as pin
    except ImportError as exc:
        raise MissingDependencyError(
            "robot models from a URDF need Pinocchio, which is not installed: "
            "pip install 'zdcontrol[robots]' (the packages pin and "
            "example-robot-data)"
        ) from exc
    return pin


def near_names(name: str, known: Sequence[str], what: str) -> str:
    """A sentence naming the known names closest to a misspelled one.

    Parameters
    ----------
    name : str
        The name given.
    known : sequence of str
        The names that exist.
    what : str
        What they name (``"frames"``), for the sentence.

    Returns
    -------
    str

    Examples
    --------
    >>> near_names("tool1", ["tool0", "base", "wrist_3_link"], "frames")
    "the nearest frames are ['tool0']"
    """
    close = difflib.get_close_matches(name, list(known), n=5, cutoff=0.5)
    if close:
        return f"the nearest {what} are {close}"
    shown = list(known)[:30]
    more = f" (and {len(known) - 30} more)" if len(known) > 30 else ""
    return f"the {what} are {shown}{more}"


def read_urdf(path: str | os.PathLike) -> str:
    """The text of a URDF file, checked to be a well-formed ``<robot>`` document.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    str
        The file's text.

    Raises
    ------
    ArgumentTypeError
        If ``path`` is not a path.
    ArgumentError
        If the file does not exist, is not a file, cannot be read or is larger
        than 20 MB.
    ModelError
        If it is not UTF-8 text or not well-formed XML with a ``<robot>`` root
        (the message gives the line and column).

    Examples
    --------
    >>> read_urdf("no_such_robot.urdf")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: the URDF file 'no_such_robot.urdf' does not ...
    """
    if isinstance(path, bytes) or not isinstance(path, str | os.PathLike):
        raise ArgumentTypeError(
            f"the URDF path must be a str or a pathlib.Path, got "
            f"{type(path).__name__} {str(path)[:80]!r}"
        )
    file = Path(path)
    if not file.exists():
        raise ArgumentError(
            f"the URDF file {str(path)!r} does not exist; give the path of a .urdf "
            "file (zd.plants.example_urdf(name) gives those of example-robot-data)"
        )
    if not file.is_file():
        raise ArgumentError(f"the URDF path {str(path)!r} is not a file")
    size = file.stat().st_size
    if size > MAX_URDF_BYTES:
        raise ArgumentError(
            f"the URDF file {str(path)!r} has {size} bytes, more than the "
            f"{MAX_URDF_BYTES} read; is it a URDF?"
        )
    try:
        raw = file.read_bytes()
    except OSError as exc:
        raise ArgumentError(f"cannot read the URDF file {str(path)!r}: {exc}") from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(
            f"the URDF file {str(path)!r} is not UTF-8 text ({exc}); is it a URDF?"
        ) from exc
    _xml_root(text, str(path))
    return text


def _xml_root(text: str, source: str) -> ET.Element:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(
            f"the URDF {source!r} is not well-formed XML ({exc}); fix the file"
        ) from exc
    if root.tag != "robot":
        raise ModelError(
            f"the URDF {source!r} has the root element <{root.tag}>, not <robot>; "
            "is it a URDF (an SDF or a xacro file must be converted first)?"
        )
    return root


@contextlib.contextmanager
def _captured_stderr():
    """Collect what C++ code writes on the process's stderr (urdfdom's errors)."""
    box = {"text": ""}
    with tempfile.TemporaryFile(mode="w+b") as sink:
        saved = os.dup(2)
        try:
            os.dup2(sink.fileno(), 2)
            yield box
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            box["text"] = sink.read().decode("utf-8", "replace")


def _parse(text: str, source: str):
    pin = pinocchio()
    with _captured_stderr() as log:
        try:
            model = pin.buildModelFromXML(text)
        except (ValueError, RuntimeError) as exc:
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        detail = " ".join(
            line.strip() for line in log["text"].splitlines() if "Error" in line
        )
        detail = detail.replace("Error: ", "").strip() or str(failure)
        raise ModelError(
            f"the URDF {source!r} is not a valid robot description: {detail[:600]}; "
            "fix the file (every link and joint needs its required elements)"
        ) from failure
    return model


@dataclass(frozen=True)
class _Actuation:
    """What the URDF's XML says about who drives each joint."""

    mimics: dict[str, str]  # joint -> the joint it mimics
    transmitted: frozenset[str] | None  # joints with a <transmission>, if any


def _actuation(root: ET.Element) -> _Actuation:
    mimics = {}
    for element in root.iter("joint"):
        mimic = element.find("mimic")
        if mimic is not None:
            mimics[element.get("name", "")] = mimic.get("joint", "")
    transmitted = {
        joint.get("name", "")
        for transmission in root.iter("transmission")
        for joint in transmission.iter("joint")
    }
    return _Actuation(mimics, frozenset(transmitted) if transmitted else None)


@dataclass(frozen=True)
class RobotDescription:
    """A checked robot: the Pinocchio model of the kept joints and their data.

    Built by :func:`describe_robot`; the robot models hold one.

    Parameters
    ----------
    text : str
        The URDF (kept so that a model pickles and rebuilds anywhere).
    source : str
        Where it came from (a path), for messages.
    robot : str
        The URDF's robot name.
    model : pinocchio.Model
        The reduced model: the kept joints only, gravity set.
    joints : tuple of str
        The kept joints' URDF names, from the base outwards.
    kinds : tuple of str
        Per joint ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
    locked : dict of str to float
        The locked joints and the position each is held at.
    damping : numpy.ndarray
        The viscous damping coefficients of the kept joints (URDF
        ``<dynamics damping>``, N m s/rad or N s/m), possibly overridden.

    Examples
    --------
    >>> from zdcontrol.plants import example_urdf
    >>> path = example_urdf("panda")
    >>> robot = describe_robot(read_urdf(path), str(path),
    ...                        joints=[f"panda_joint{k}" for k in range(1, 8)])
    >>> robot.robot, robot.locked
    ('panda', {'panda_finger_joint1': 0.0, 'panda_finger_joint2': 0.0})
    """

    text: str
    source: str
    robot: str
    model: Any
    joints: tuple[str, ...]
    kinds: tuple[str, ...]
    locked: dict[str, float]
    damping: np.ndarray

    @property
    def continuous(self) -> tuple[bool, ...]:
        """Per joint, whether it is continuous (``(cos, sin)`` in Pinocchio's q)."""
        return tuple(kind == "continuous" for kind in self.kinds)

    def options(self) -> dict:
        """The keyword arguments of :func:`describe_robot` that rebuild it."""
        return {
            "joints": list(self.joints),
            "lock_positions": dict(self.locked),
            "gravity": self.model.gravity.linear.copy(),
            "damping": self.damping.copy(),
        }


def _kind(shortname: str) -> str | None:
    for kind, names in (
        ("revolute", _REVOLUTE),
        ("continuous", _CONTINUOUS),
        ("prismatic", _PRISMATIC),
    ):
        if shortname in names:
            return kind
    return None


def _kept_joints(full, joints, source: str) -> list[str]:
    names = [full.names[i] for i in range(1, full.njoints)]
    if joints is None:
        return names
    if isinstance(joints, str) or not isinstance(joints, Sequence):
        raise ArgumentTypeError(
            f"joints must be a list of joint names, got {type(joints).__name__} "
            f"{str(joints)[:80]!r}"
        )
    chosen = list(joints)
    check_names(chosen, "the joint names in joints")
    for name in chosen:
        if name not in names:
            raise ArgumentError(
                f"the URDF {source!r} has no movable joint {name!r}; "
                + near_names(name, names, "movable joints")
            )
    if not chosen:
        raise ArgumentError("joints is empty; keep at least one joint")
    dupes = sorted({n for n in chosen if chosen.count(n) > 1})
    if dupes:
        raise ArgumentError(f"joints names {dupes} more than once")
    return [n for n in names if n in chosen]


def _check_types(full, kept: list[str], source: str) -> list[str]:
    kinds = []
    for name in kept:
        short = full.joints[full.getJointId(name)].shortname()
        kind = _kind(short)
        if kind is None:
            what = {
                "JointModelFreeFlyer": "a floating joint (6 degrees of freedom)",
                "JointModelPlanar": "a planar joint (3 degrees of freedom)",
            }.get(short, f"a joint of Pinocchio type {short}")
            raise ModelError(
                f"joint {name!r} of {source!r} is {what}: a floating-base robot "
                "(a humanoid, a quadruped, a drone) cannot be modelled with "
                "torques on every joint from a fixed base; the URDF models take "
                "revolute, continuous and prismatic joints only. Lock it (leave it "
                "out of joints=) to study the rest bolted to the world"
            )
        kinds.append(kind)
    return kinds


def _check_mimic_and_passive(kept: list[str], actuation: _Actuation, source: str):
    for name in kept:
        others = [n for n in kept if n != name]
        if name in actuation.mimics:
            raise ModelError(
                f"joint {name!r} of {source!r} mimics joint "
                f"{actuation.mimics[name]!r} (a <mimic> element): it is driven by "
                "another joint, not by its own motor, and the URDF models give every "
                f"joint its own torque. Lock it: pass joints={others}"
            )
        if actuation.transmitted is not None and name not in actuation.transmitted:
            raise ModelError(
                f"joint {name!r} of {source!r} has no <transmission> while other "
                "joints have one: a passive joint, which no motor drives, while the "
                "URDF models give every joint its own torque (an underactuated arm "
                f"is not supported). Lock it: pass joints={others}"
            )


def _check_chain(model, source: str) -> None:
    children: dict[int, list[int]] = {}
    for i in range(1, model.njoints):
        children.setdefault(model.parents[i], []).append(i)
    for parent, kids in children.items():
        if len(kids) > 1:
            at = "the base" if parent == 0 else f"joint {model.names[parent]!r}"
            branches = [model.names[k] for k in kids]
            chain = _longest_chain(model, children)
            raise ModelError(
                f"the joints of {source!r} do not form one serial chain: after {at} "
                f"the tree branches into {branches}. A humanoid or a quadruped "
                "(limbs on a floating base) cannot be modelled from a fixed base, "
                "and a tree (fingers of a gripper, two arms) has no single "
                "end-effector chain; the URDF models are serial chains. Select one "
                f"chain with joints=[...], e.g. joints={chain}"
            )


def _longest_chain(model, children: dict[int, list[int]]) -> list[str]:
    best: list[int] = []
    stack = [(k, [k]) for k in children.get(0, [])]
    while stack:
        joint, path = stack.pop()
        if len(path) > len(best):
            best = path
        stack += [(k, [*path, k]) for k in children.get(joint, [])]
    return [model.names[i] for i in best]


def _lock_configuration(full, pin, locked: list[str], lock_positions):
    positions = check_mapping(lock_positions, "lock_positions", allowed=locked)
    q = pin.neutral(full)
    held = {}
    for name in locked:
        joint = full.joints[full.getJointId(name)]
        kind = _kind(joint.shortname())
        if kind is None:
            value = 0.0
        elif name in positions:
            value = check_real(positions[name], f"lock_positions[{name!r}]")
        else:
            low = full.lowerPositionLimit[joint.idx_q]
            high = full.upperPositionLimit[joint.idx_q]
            value = 0.0 if kind == "continuous" else float(np.clip(0.0, low, high))
        if kind == "continuous":
            q[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
        elif kind is not None:
            q[joint.idx_q] = value
        held[name] = value
    return q, held


def _gravity(gravity) -> np.ndarray | None:
    if gravity is None:
        return None
    vector = check_real_array(gravity, "gravity", ndim=1)
    if vector.size != 3:
        raise ArgumentError(
            f"gravity must be a 3-vector in the world frame (m/s^2), e.g. "
            f"[0, 0, -9.81]; got {vector.size} entries"
        )
    return vector


def _damping(damping, model, source: str) -> np.ndarray:
    if damping is None:
        return np.array(model.damping, dtype=float)
    values = check_real_array(damping, "damping", ndim=1)
    if values.size != model.nv:
        raise ArgumentError(
            f"damping needs one viscous coefficient per kept joint ({model.nv} for "
            f"{source!r}), got {values.size}"
        )
    if np.any(values < 0):
        raise ArgumentError(
            f"damping coefficients must be >= 0 (viscous friction), got {values}"
        )
    return values


def describe_robot(
    text: str,
    source: str,
    *,
    joints: Sequence[str] | None = None,
    lock_positions: Mapping[str, float] | None = None,
    gravity=None,
    damping=None,
) -> RobotDescription:
    """Check a URDF and reduce it to the serial chain of the kept joints.

    Parameters
    ----------
    text : str
        The URDF (from :func:`read_urdf`).
    source : str
        Where it came from, for messages.
    joints : sequence of str, optional
        The URDF names of the joints to keep, each driven by its own torque;
        every other movable joint is locked. Default: every movable joint.
    lock_positions : mapping of str to float, optional
        The position (rad or m) at which a locked joint is held; default 0,
        or the nearest joint limit when 0 is outside the limits.
    gravity : array_like of 3 floats, optional
        The gravity vector in the world frame (m/s^2); default Pinocchio's
        ``[0, 0, -9.81]``.
    damping : array_like, optional
        Viscous joint damping, one coefficient >= 0 per kept joint (N m s/rad
        or N s/m); default the URDF's ``<dynamics damping>`` values (0 where
        the URDF gives none).

    Returns
    -------
    RobotDescription

    Raises
    ------
    ModelError
        For a URDF that Pinocchio cannot read (with urdfdom's reason), a
        floating or planar joint, a tree of joints, a mimic or a passive joint.
    ArgumentError, ArgumentTypeError
        For an unknown joint name (the nearest ones are listed), a bad
        ``gravity`` or ``damping``.

    Warns
    -----
    ModelWarning
        When a kept joint has Coulomb friction in the URDF (``<dynamics
        friction>``), which the models leave out.

    Examples
    --------
    >>> text = '''<robot name="one"><link name="base"/><link name="arm">
    ...   <inertial><mass value="1"/><origin xyz="0.5 0 0"/>
    ...   <inertia ixx="0" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    ... </link><joint name="hinge" type="continuous"><parent link="base"/>
    ...   <child link="arm"/><axis xyz="0 -1 0"/></joint></robot>'''
    >>> robot = describe_robot(text, "one.urdf")
    >>> robot.joints, robot.kinds, robot.model.nq, robot.model.nv
    (('hinge',), ('continuous',), 2, 1)
    """
    pin = pinocchio()
    root = _xml_root(text, source)
    full = _parse(text, source)
    kept = _kept_joints(full, joints, source)
    locked = [
        full.names[i] for i in range(1, full.njoints) if full.names[i] not in kept
    ]
    kinds = _check_types(full, kept, source)
    _check_mimic_and_passive(kept, _actuation(root), source)
    qref, held = _lock_configuration(full, pin, locked, lock_positions)
    ids = [full.getJointId(name) for name in locked]
    model = pin.buildReducedModel(full, ids, qref) if ids else full.copy()
    _check_chain(model, source)
    vector = _gravity(gravity)
    if vector is not None:
        model.gravity.linear = vector
    friction = np.array(model.friction, dtype=float)
    if np.any(friction != 0):
        rubbing = [model.names[int(i) + 1] for i in np.flatnonzero(friction)]
        warnings.warn(
            f"joints {rubbing} of {source!r} have Coulomb friction in the URDF "
            f"({friction[friction != 0].tolist()}); the models leave it out (it is "
            "not a smooth input-affine term): the plant is the rigid-body dynamics "
            "with viscous damping only",
            ModelWarning,
            stacklevel=4,  # the call of from_urdf or symbolic_from_urdf
        )
    return RobotDescription(
        text=text,
        source=source,
        robot=root.get("name", "robot"),
        model=model,
        joints=tuple(model.names[i] for i in range(1, model.njoints)),
        kinds=tuple(kinds),
        locked=held,
        damping=_damping(damping, model, source),
    )
