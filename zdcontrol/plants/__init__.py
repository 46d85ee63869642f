"""Ready-made plants.

- :func:`flexible_joint`: the paper's single-link manipulator with a flexible
  joint, eqs. (17)-(18), with Table 1's values.
- :func:`pendulum`: a damped pendulum driven by a torque, for examples.
- :func:`two_link_arm`, :func:`flexible_joint_arm`, :func:`pendubot`:
  multi-joint manipulators (see :mod:`zdcontrol.plants.arms`).
"""

from .arms import ARM, flexible_joint_arm, pendubot, two_link_arm
from .flexible_joint import TABLE1, flexible_joint
from .pendulum import pendulum

__all__ = [
    "ARM",
    "TABLE1",
    "flexible_joint",
    "flexible_joint_arm",
    "pendubot",
    "pendulum",
    "two_link_arm",
]
