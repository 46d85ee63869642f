"""What the one design core reads of a robot model: its terms, algebra and Case.

A :class:`~zdcontrol.model.robot.RobotModel` is a numeric
:class:`~zdcontrol.model.base.Model`; the structure analysis, the design
record, the laws of :mod:`zdcontrol.design.laws`, the controller block and
:func:`~zdcontrol.closed_loop` treat it as any model. This module holds the
three things it gives them beyond the numbers of its design terms:

- :class:`RobotDecoupling`, the decoupling matrix ``A`` at one state as the
  laws receive it from :meth:`~zdcontrol.model.robot.RobotModel.design_values`:
  the matrix (numpy reads it as one) with the state and the drift it was
  computed at, so that the exact solve needs no second pass;
- :class:`RobotAlgebra`, the numeric algebra of its laws, whose exact solve
  of ``A u = b`` is the robot's inverse dynamics: joint outputs the computed
  torque ``u = RNEA(q, v, drift + b) + D v``; a frame the minimum-norm joint
  acceleration with the damping of the self-motion (gain
  ``model.null_damping``), then RNEA (see
  :meth:`~zdcontrol.model.robot.RobotModel.inverse_dynamics`,
  ``redundancy="acceleration"``). The damped solves of the regularized and
  ZG laws and the gradient of ZGD and GD are the laws' own, on the matrix
  ``A`` (torque space; they leave the self-motion of a redundant arm to the
  plant);
- :func:`decoupling_case`, the Case of ``A`` from the physics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import SingularityError
from .algebra import NumericAlgebra

__all__ = ["RobotAlgebra", "RobotDecoupling", "decoupling_case"]


@dataclass(frozen=True, eq=False)
class RobotDecoupling:
    """The decoupling matrix of a robot model at one state.

    numpy reads it as the matrix (``numpy.asarray(A)``); the robot's algebra
    also reads the state and the drift.

    Parameters
    ----------
    matrix : numpy.ndarray
        ``A``, ``p x m`` (``M^-1`` or ``J M^-1``).
    state : numpy.ndarray
        The state ``[q, v]`` it was computed at.
    drift : numpy.ndarray
        ``L_f^2 h`` at that state (``d2y/dt2`` at zero torque).

    Examples
    --------
    >>> import numpy as np
    >>> A = RobotDecoupling(np.eye(2), np.zeros(4), np.zeros(2))
    >>> np.atleast_2d(A) @ np.ones(2)
    array([1., 1.])
    """

    matrix: np.ndarray
    state: np.ndarray
    drift: np.ndarray

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        return self.matrix if dtype is None else self.matrix.astype(dtype)


class RobotAlgebra(NumericAlgebra):
    """The numpy algebra of a robot's laws, its exact solve the inverse dynamics.

    Parameters
    ----------
    model : RobotModel
        The robot.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
    >>> x = arm.state([0, -1, 1, 0, 1, 0], [0.1] * 6)
    >>> _, _, drift, A = arm.design_values(x, (2,) * 6)
    >>> u = RobotAlgebra(arm).solve(A, np.ones(6))
    >>> bool(np.allclose(np.asarray(A) @ u, np.ones(6)))
    True
    """

    def __init__(self, model):
        self.model = model

    def solve(self, A, b) -> np.ndarray:
        """``u`` with ``A u = b``: the robot's inverse dynamics at ``A``'s state.

        Where a frame's Jacobian has lost rank (a kinematic singularity; the
        block's guard reports it), the least-squares solution instead.

        Parameters
        ----------
        A : RobotDecoupling or array_like
            From :meth:`RobotModel.design_values`; a plain matrix is solved
            as :class:`NumericAlgebra` does.
        b : numpy.ndarray
            One entry per output.

        Returns
        -------
        numpy.ndarray
            One torque per joint.
        """
        if not isinstance(A, RobotDecoupling):
            return super().solve(A, b)
        model = self.model
        acceleration = A.drift + np.asarray(b, dtype=float)
        try:
            return model.exact_torque(A.state, acceleration)
        except SingularityError:
            return np.linalg.lstsq(A.matrix, b, rcond=None)[0]


def decoupling_case(model) -> tuple[int, str] | None:
    """The Case of a robot's decoupling matrix, from its physics.

    - Joint outputs: ``det A = 1 / det M(q) > 0`` (the mass matrix is
      positive definite): Case I.
    - A frame moved by revolute and continuous joints only: Case II. The
      configurations form a compact set (a torus), so ``|p(q)|^2`` has a
      maximum; there ``p^T J = 0`` with ``p != 0`` (the frame moves, so its
      farthest reach is not the origin), hence ``J`` and ``A = J M^-1`` lose
      rank: ``det(A A^T) = 0`` at the arm's reach (and at its other kinematic
      singularities).
    - A frame moved by a prismatic joint too: undecided (None; the analysis
      states its numeric verdict).

    Parameters
    ----------
    model : RobotModel

    Returns
    -------
    tuple of (int, str) or None
        The reason reads after the divisor's name (``"det A = ..."``).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
    >>> decoupling_case(arm)[0]
    1
    """
    if model.frame is None:
        return 1, "= 1 / det M(q) > 0 (the mass matrix is positive definite)"
    if "prismatic" in model.description.kinds:
        return None
    return (
        2,
        f"= 0 where the Jacobian of frame {model.frame!r} loses rank "
        "(kinematic singularities; an arm of revolute joints has them: at its "
        "farthest reach p^T J = 0)",
    )
