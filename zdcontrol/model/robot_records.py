"""The records a robot model returns: its design terms, the conditioning of its
decoupling matrix, and the kinematics of its output frame at one state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DecouplingConditioning", "DesignTerms", "FrameKinematics"]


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
class FrameKinematics:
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
        The numeric rank: the singular values of ``B`` (see ``tol``) above
        ``tol``.
    singular_values : numpy.ndarray
        In decreasing order (``min(p, m)`` of them).
    condition_number : float
        Largest over smallest singular value (``inf`` at a singular state).
    tol : float
        The rank tolerance ``sqrt(p eps) ||B||_F`` on the singular values
        of ``B = M^-1``, or of the frame Jacobian ``B = J`` (``rank A = rank
        J``; see :func:`~zdcontrol.model.robot_dynamics.rank_tolerance`).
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
