"""Ready-made plants.

- :func:`flexible_joint`: the paper's single-link manipulator with a flexible
  joint, eqs. (17)-(18), with Table 1's values.
- :func:`pendulum`: a damped pendulum driven by a torque, for examples.
"""

from .flexible_joint import TABLE1, flexible_joint
from .pendulum import pendulum

__all__ = ["TABLE1", "flexible_joint", "pendulum"]
