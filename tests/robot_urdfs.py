"""URDFs written by the tests: planar two-link arm, 3-joint spatial arm, random
chains, and broken robots for the bad-input tests.

Each function returns the URDF text; :func:`write` stores it in a directory.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from zdcontrol.plants import ARM


def write(directory: Path, name: str, text: str) -> Path:
    path = Path(directory) / f"{name}.urdf"
    path.write_text(text)
    return path


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def link(name: str, mass=None, com=(0, 0, 0), inertia=None, rpy=(0, 0, 0)) -> str:
    """A link; ``inertia`` is ``(ixx, ixy, ixz, iyy, iyz, izz)`` at the COM."""
    if mass is None:
        return f'<link name="{name}"/>'
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    return (
        f'<link name="{name}"><inertial><origin xyz="{_fmt(com)}" rpy="{_fmt(rpy)}"/>'
        f'<mass value="{float(mass)!r}"/><inertia ixx="{ixx!r}" ixy="{ixy!r}" '
        f'ixz="{ixz!r}" iyy="{iyy!r}" iyz="{iyz!r}" izz="{izz!r}"/></inertial></link>'
    )


def joint(
    name,
    kind,
    parent,
    child,
    xyz=(0, 0, 0),
    rpy=(0, 0, 0),
    axis=(0, 0, 1),
    limit=(-3.0, 3.0, 50.0, 5.0),
    damping=None,
    friction=None,
    mimic=None,
) -> str:
    """A joint; ``limit`` is ``(lower, upper, effort, velocity)`` or None."""
    body = (
        f'<parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>'
    )
    if kind != "fixed":
        body += f'<axis xyz="{_fmt(axis)}"/>'
    if limit is not None and kind != "fixed":
        lo, hi, effort, velocity = limit
        body += (
            f'<limit lower="{lo!r}" upper="{hi!r}" effort="{effort!r}" '
            f'velocity="{velocity!r}"/>'
        )
    if damping is not None or friction is not None:
        body += (
            f'<dynamics damping="{float(damping or 0)!r}" '
            f'friction="{float(friction or 0)!r}"/>'
        )
    if mimic is not None:
        body += f'<mimic joint="{mimic}" multiplier="1" offset="0"/>'
    return f'<joint name="{name}" type="{kind}">{body}</joint>'


def robot(name: str, *parts: str) -> str:
    return (
        f'<?xml version="1.0"?>\n<robot name="{name}">\n'
        + "\n".join(parts)
        + "\n</robot>\n"
    )


#: Inertia of the links of :func:`yaw_pitch_roll` (at the COM).
_YPR_INERTIA = (0.02, 0.001, 0.0, 0.03, 0.002, 0.025)


#: A start and path of :func:`yaw_pitch_roll` through +-pi: the joints start at
#: ``YPR_Q0`` with speeds ``YPR_V0``, the paths at ``YPR_Q0 - YPR_OFFSETS`` and
#: move at ``YPR_RATES`` (yaw up through +pi at 0.06 s, roll down through -pi
#: at 0.12 s).
YPR_Q0 = np.array([3.0, -0.4, -3.0])
YPR_V0 = np.array([1.0, -0.2, -1.0])
YPR_OFFSETS = np.array([0.04, -0.03, 0.05])
YPR_RATES = np.array([1.5, 0.2, -1.5])


def yaw_pitch_roll(turning: str = "continuous") -> str:
    """A continuous yaw joint, a revolute pitch, a continuous roll: nq 5, nv 3.

    ``turning="revolute"``: its twin with revolute yaw and roll joints
    (limits +-100 rad, no effort limit reached), nq 3: the same dynamics in
    the unwrapped angles.
    """
    limit = None if turning == "continuous" else (-100.0, 100.0, 1e9, 100.0)
    return robot(
        "yaw_pitch_roll",
        link("base"),
        link("turret", 2.0, (0.01, 0.0, 0.1), _YPR_INERTIA),
        link("upper", 1.5, (0.2, 0.01, 0.0), _YPR_INERTIA),
        link("hand", 0.8, (0.05, 0.02, 0.01), _YPR_INERTIA),
        joint("yaw", turning, "base", "turret", limit=limit),
        joint("pitch", "revolute", "turret", "upper", xyz=(0, 0, 0.2), axis=(0, 1, 0)),
        joint(
            "roll",
            turning,
            "upper",
            "hand",
            xyz=(0.4, 0, 0),
            axis=(1, 0, 0),
            limit=limit,
        ),
    )


def planar_two_link(params=None, axis=(0, -1, 0)) -> str:
    """The arm of ``zd.plants.two_link_arm``: joints ``q1, q2`` about ``axis``.

    With ``axis = (0, -1, 0)`` and gravity ``-z`` the angles are measured from
    the horizontal, positive upwards, as in ``two_link_arm``.
    """
    p = {**ARM, **(params or {})}
    rod = [(p["I1"], p["m1"], p["lc1"]), (p["I2"], p["m2"], p["lc2"])]
    links = [link("base")]
    for k, (inertia, mass, lc) in enumerate(rod, start=1):
        links.append(
            link(
                f"link{k}",
                mass,
                (lc, 0, 0),
                (1e-4, 0.0, 0.0, inertia, 0.0, inertia),
            )
        )
    links.append(link("tip"))
    return robot(
        "planar2",
        *links,
        joint("q1", "revolute", "base", "link1", axis=axis, limit=(-4, 4, 100, 10)),
        joint(
            "q2",
            "revolute",
            "link1",
            "link2",
            xyz=(p["l1"], 0, 0),
            axis=axis,
            limit=(-4, 4, 100, 10),
        ),
        joint("tip_joint", "fixed", "link2", "tip", xyz=(p["l2"], 0, 0)),
    )


def spatial_three_joint(kinds=("revolute", "revolute", "revolute"), damping=None):
    """A 3-joint elbow arm with tilted origins, off-diagonal inertias and a tool."""
    damping = damping or (None, None, None)
    return robot(
        "spatial3",
        link("base", 4.0, (0, 0, 0.05), (0.02, 0, 0, 0.02, 0, 0.03)),
        link(
            "shoulder",
            2.0,
            (0.0, 0.02, 0.1),
            (0.012, 0.001, 0.0005, 0.01, 0.0008, 0.008),
        ),
        link(
            "upper", 3.0, (0.2, 0.0, 0.01), (0.004, 0.0007, -0.0003, 0.05, 0.0002, 0.05)
        ),
        link(
            "fore",
            1.5,
            (0.15, 0.01, 0.0),
            (0.002, -0.0001, 0.0002, 0.02, 0.0003, 0.021),
        ),
        link("tool"),
        joint(
            "base_yaw",
            kinds[0],
            "base",
            "shoulder",
            xyz=(0, 0, 0.1),
            axis=(0, 0, 1),
            damping=damping[0],
        ),
        joint(
            "shoulder_pitch",
            kinds[1],
            "shoulder",
            "upper",
            xyz=(0.0, 0.05, 0.2),
            rpy=(0.1, 0.0, 0.05),
            axis=(0, 1, 0),
            damping=damping[1],
        ),
        joint(
            "elbow_pitch",
            kinds[2],
            "upper",
            "fore",
            xyz=(0.4, 0.0, 0.0),
            rpy=(0.0, 0.2, 0.0),
            axis=(0, 0.6, 0.8),
            damping=damping[2],
        ),
        joint("tool_joint", "fixed", "fore", "tool", xyz=(0.3, 0.0, 0.02)),
    )


def _inertia(rng) -> tuple:
    """A physically consistent inertia tensor (principal moments, rotated)."""
    a, b = rng.uniform(0.01, 0.1, size=2)
    c = rng.uniform(abs(a - b) + 1e-3, a + b)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    tensor = q @ np.diag([a, b, c]) @ q.T
    return (
        tensor[0, 0],
        tensor[0, 1],
        tensor[0, 2],
        tensor[1, 1],
        tensor[1, 2],
        tensor[2, 2],
    )


def random_chain(seed: int, n: int, kinds=None) -> str:
    """A serial chain of ``n`` joints with random axes, origins and inertias."""
    rng = np.random.default_rng(seed)
    kinds = kinds or ["revolute"] * n
    parts = [link("base")]
    for k in range(n):
        parts.append(
            link(
                f"l{k}",
                rng.uniform(0.5, 3.0),
                rng.uniform(-0.2, 0.2, size=3),
                _inertia(rng),
                rng.uniform(-1, 1, size=3),
            )
        )
        axis = rng.standard_normal(3)
        limit = (-2.5, 2.5, 80.0, 4.0) if kinds[k] != "continuous" else None
        parts.append(
            joint(
                f"j{k}",
                kinds[k],
                "base" if k == 0 else f"l{k - 1}",
                f"l{k}",
                xyz=rng.uniform(-0.3, 0.3, size=3),
                rpy=rng.uniform(-1.5, 1.5, size=3),
                axis=axis / np.linalg.norm(axis),
                limit=limit,
            )
        )
    parts.append(link("end"))
    parts.append(joint("end_joint", "fixed", f"l{n - 1}", "end", xyz=(0.1, 0.05, 0.0)))
    return robot(f"chain{n}", *parts)
