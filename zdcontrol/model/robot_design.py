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
  ``A`` (torque space); their command goes through
  :meth:`RobotAlgebra.command`, which adds the torque in the null space of
  ``A`` that damps the self-motion of a redundant arm at the same rate;
- :func:`decoupling_case`, the Case of ``A`` from the physics;
- :class:`RobotDesignInterface`, the base of
  :class:`~zdcontrol.model.robot.RobotModel` that answers the design core:
  the terms ``L_f^k h_i`` and ``L_G L_f^k h_i`` as functions of the state,
  all of them at once (:meth:`~RobotDesignInterface.design_values`), the
  algebra and its exact solve, the structure and the reach of a path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import ArgumentError, ArgumentTypeError, SingularityError
from .algebra import NumericAlgebra
from .robot_dynamics import PinocchioDynamics
from .robot_reach import PathReach, check_path, path_reach
from .structure import VectorRelativeDegree, vector_relative_degree

__all__ = [
    "RobotAlgebra",
    "RobotDecoupling",
    "RobotDesignInterface",
    "decoupling_case",
]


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

    def command(self, A, u) -> np.ndarray:
        """A torque-space law's command with the self-motion damped.

        On a redundant arm with a frame output, ``u`` plus the torque in the
        null space of ``A`` that makes the joint acceleration's null-space
        part ``-(I - J^+ J) k v`` with ``k = model.null_damping``, as the
        exact solve's (:meth:`solve`): ``A`` maps ``u`` and the command to
        the same output acceleration, so the law's output equations and its
        own states are unchanged; only the zero dynamics (the self-motion)
        are damped. Else ``u``.

        Parameters
        ----------
        A : RobotDecoupling or array_like
            From :meth:`RobotModel.design_values`; a plain matrix keeps
            ``u``.
        u : numpy.ndarray
            One torque per joint.

        Returns
        -------
        numpy.ndarray
            The command, one torque per joint.

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> panda = zd.plants.from_urdf(
        ...     zd.plants.example_urdf("panda"), frame="panda_link8",
        ...     joints=[f"panda_joint{k}" for k in range(1, 8)])
        >>> x = panda.state(None, [0.3] * 7)
        >>> _, _, drift, A = panda.design_values(x, (2, 2, 2))
        >>> u = np.ones(7)
        >>> damped = RobotAlgebra(panda).command(A, u)
        >>> bool(np.allclose(np.asarray(A) @ damped, np.asarray(A) @ u))
        True
        """
        u = np.asarray(u, dtype=float)
        if not isinstance(A, RobotDecoupling):
            return u
        model = self.model
        return model._damp_self_motion(A.state, u, model.null_damping)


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


class RobotDesignInterface(PinocchioDynamics):
    """What the one design core reads of a robot model (a base class).

    Every output has relative degree 2; the terms are computed by the
    model's Pinocchio evaluations
    (:class:`~zdcontrol.model.robot_dynamics.PinocchioDynamics`).
    """

    null_damping: float

    def lie(self, i: int, k: int):
        """``x -> L_f^k h_i(x)`` for ``k = 0, 1, 2`` (see :meth:`Model.lie
        <zdcontrol.model.base.Model.lie>`): ``y_i``, ``dy_i/dt``, the drift.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order (every output has degree 2).

        Returns
        -------
        callable
        """
        self._check_term(i, k, 2)
        if k == 2:
            return lambda x: float(self._terms(_float(x)).drift[i])
        return lambda x: float(self._chain(_float(x))[k][i])

    def lie_coupling(self, i: int, k: int):
        """``x -> L_G L_f^k h_i(x)``: zero for ``k = 0``, row ``i`` of ``A`` for 1.

        Parameters
        ----------
        i, k : int
            The output (from 0) and the order ``k < 2``.

        Returns
        -------
        callable
            ``x -> array (m,)``.
        """
        self._check_term(i, k, 1)
        if k == 0:
            return lambda x: np.zeros(self.nv)
        return lambda x: self._terms(_float(x)).decoupling[i].copy()

    def output_function(self, i: int):
        """``x -> h_i(x)``: a joint position or a frame coordinate.

        Parameters
        ----------
        i : int
            The output's index, ``0 .. p - 1``.

        Returns
        -------
        callable
            ``x -> float`` at a state ``[q, v]``.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For ``i`` that is not an int or names no output.
        """
        self._check_term(i, 0, 0)
        return lambda x: float(self._output(_float(x))[i])

    def _check_term(self, i, k, top: int) -> None:
        for value, what, bound in ((i, "i", len(self.output_names) - 1), (k, "k", top)):
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise ArgumentTypeError(f"{what} must be an int, got {value!r}")
            if not 0 <= value <= bound:
                raise ArgumentError(
                    f"{what} = {value} is outside 0..{bound} for {self.name} "
                    "(outputs from 0; every output has relative degree 2)"
                )

    def design_values(self, x, degrees):
        """Every design term at one state in one Pinocchio pass.

        Parameters
        ----------
        x : numpy.ndarray
            The state ``[q, v]``.
        degrees : tuple of int
            The relative degrees (2 for every output).

        Returns
        -------
        outputs, chains, drift, A
            As :meth:`Model.design_values
            <zdcontrol.model.base.Model.design_values>`; ``A`` is a
            :class:`~zdcontrol.model.robot_design.RobotDecoupling` (numpy
            reads it as the matrix).

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> y, chains, drift, A = arm.design_values(arm.state([0, -1, 1, 0, 1, 0]),
        ...                                         (2, 2, 2))
        >>> y.shape, len(chains), np.asarray(A).shape
        ((3,), 3, (3, 6))
        """
        state = _float(x)
        terms = self._terms(state)
        chain = terms.chain
        A = RobotDecoupling(terms.decoupling, state, terms.drift)
        return chain[:, 0], tuple(chain), terms.drift, A

    def algebra(self) -> RobotAlgebra:
        """The algebra of the laws: the exact solve is the inverse dynamics.

        Returns
        -------
        RobotAlgebra
        """
        return RobotAlgebra(self)

    def exact_torque(self, x, acceleration) -> np.ndarray:
        """The torque of the laws' exact solve: ``inverse_dynamics`` unchecked.

        Joint outputs the computed torque; a frame the minimum-norm joint
        acceleration with the self-motion damped at the rate
        :attr:`null_damping` (``redundancy="acceleration"``).

        Parameters
        ----------
        x : numpy.ndarray
            The state (float, not checked).
        acceleration : numpy.ndarray
            The wanted ``d2y/dt2``.

        Returns
        -------
        numpy.ndarray

        Raises
        ------
        SingularityError
            At a kinematic singularity (``t`` NaN).
        """
        return self._inverse_dynamics(
            x, acceleration, "acceleration", self.null_damping
        )

    def decoupling_case(self) -> tuple[int, str] | None:
        """The Case from the physics (see :mod:`zdcontrol.model.robot_design`).

        Returns
        -------
        tuple of (int, str) or None
        """
        return decoupling_case(self)

    def vector_relative_degree(self) -> VectorRelativeDegree:
        """The structure: degree 2 per output, ``A`` numeric.

        Returns
        -------
        VectorRelativeDegree

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> vrd = arm.vector_relative_degree()
        >>> vrd.degrees, vrd.rank, vrd.case
        ((2, 2, 2), 3, 2)
        """
        return vector_relative_degree(self)

    def path_reach(self, times, points, *, tol: float = 1e-6, seeds: int = 8):
        """How far a sampled path is from the frame's workspace.

        See :func:`~zdcontrol.model.robot_reach.path_reach` (numeric: bounded
        inverse kinematics from seeded starts).

        Parameters
        ----------
        times : array_like
            Sampled times.
        points : array_like
            ``3 x len(times)`` positions (m).
        tol : float, default 1e-6
            Distance (m) above which a point is out of reach.
        seeds : int, default 8
            Seeded starting configurations.

        Returns
        -------
        PathReach

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
        >>> far = np.array([[0.5, 2.0], [0.0, 0.0], [0.3, 0.3]])
        >>> arm.path_reach([0.0, 1.0], far).infeasible_intervals
        [(1.0, 1.0)]
        """
        return path_reach(self, times, points, tol=tol, seeds=seeds)

    def check_path(
        self, times, points, *, tol: float = 1e-6, seeds: int = 8
    ) -> PathReach:
        """Check that the frame can reach a sampled path (see :meth:`path_reach`).

        Parameters
        ----------
        times, points, tol, seeds
            As :meth:`path_reach`.

        Returns
        -------
        PathReach

        Raises
        ------
        InfeasiblePathError
            At the first sampled time out of reach.
        """
        return check_path(self, times, points, tol=tol, seeds=seeds)


def _float(x) -> np.ndarray:
    return np.asarray(x, dtype=float).ravel()
