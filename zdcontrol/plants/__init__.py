"""Ready-made plants.

- :func:`flexible_joint`: the paper's single-link manipulator with a flexible
  joint, eqs. (17)-(18), with Table 1's values.
- :func:`pendulum`: a damped pendulum driven by a torque, for examples.
- :func:`two_link_arm`, :func:`flexible_joint_arm`, :func:`pendubot`:
  multi-joint manipulators (see :mod:`zdcontrol.plants.arms`).
- :func:`from_urdf`, :func:`symbolic_from_urdf`, :func:`example_urdf`: any
  serial arm from its URDF, numerically through Pinocchio or symbolically
  (see :mod:`zdcontrol.plants.urdf`; the ``robots`` extra).
"""

from .arms import ARM, flexible_joint_arm, pendubot, two_link_arm
from .flexible_joint import TABLE1, flexible_joint
from .pendulum import pendulum
from .urdf import EXAMPLE_URDFS, example_urdf, from_urdf, symbolic_from_urdf

__all__ = [
    "ARM",
    "EXAMPLE_URDFS",
    "TABLE1",
    "example_urdf",
    "flexible_joint",
    "flexible_joint_arm",
    "from_urdf",
    "pendubot",
    "pendulum",
    "symbolic_from_urdf",
    "two_link_arm",
]
