"""The coordinates of a robot model: Pinocchio's q and v, and the joint positions.

A revolute or prismatic joint has one entry of ``q``, a continuous joint two,
``(cos theta, sin theta)`` (so ``nq >= nv``). :class:`RobotCoordinates` (a
base of :class:`~zdcontrol.model.robot.RobotModel`) holds the index arrays of
the two kinds, splits and checks states, builds them from joint positions
(:meth:`~RobotCoordinates.state`), reads the positions back and samples seeded
configurations within the joint limits.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..base.validation import (
    check_real_array,
)
from ..exceptions import (
    ArgumentError,
)

__all__ = ["RobotCoordinates"]

#: Seed of the configurations sampled to check a frame output.
_SEED = 20231605


class RobotCoordinates:
    """The coordinate bookkeeping of a robot model (a base class).

    Reads ``pin_model``, ``description``, ``joints``, ``name``, ``nq`` and
    ``nv`` of the model.
    """

    pin_model: Any
    description: Any
    joints: tuple[str, ...]
    name: str
    nq: int
    nv: int
    output_names: tuple[str, ...]

    @property
    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` joint position limits in joint coordinates.

        Angles (rad) for revolute joints, metres for prismatic ones,
        ``(-inf, inf)`` for continuous joints.
        """
        low = np.array(self.pin_model.lowerPositionLimit, dtype=float)
        high = np.array(self.pin_model.upperPositionLimit, dtype=float)
        lower = np.full(self.nv, -np.inf)
        upper = np.full(self.nv, np.inf)
        lower[self._plain_v] = low[self._plain_q]
        upper[self._plain_v] = high[self._plain_q]
        return lower, upper

    # -- coordinates ----------------------------------------------------------
    def _index_continuous(self, continuous) -> None:
        plain_q, plain_v, cos_q, sin_q, cont_v = [], [], [], [], []
        for j, cont in enumerate(continuous):
            joint = self.pin_model.joints[j + 1]
            if cont:
                cos_q.append(joint.idx_q)
                sin_q.append(joint.idx_q + 1)
                cont_v.append(joint.idx_v)
            else:
                plain_q.append(joint.idx_q)
                plain_v.append(joint.idx_v)
        self._plain_q, self._plain_v = np.array(plain_q, int), np.array(plain_v, int)
        self._cos_q, self._sin_q = np.array(cos_q, int), np.array(sin_q, int)
        self._cont_v = np.array(cont_v, int)

    def _split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, v)`` of a float state, the ``(cos, sin)`` pairs normalized.

        A pair ``(0, 0)`` holds no angle. A block reading the plant's states
        as inputs gets zeros in python-control's first pass through an
        interconnection (before the signals propagate, their values then
        discarded): read as angle 0 here, so that the pass stays finite. The
        plant's own state is checked by :meth:`_check_plant_state`.
        """
        if not self._cos_q.size:
            return x[: self.nq], x[self.nq :]
        q = x[: self.nq].copy()
        norm = np.hypot(q[self._cos_q], q[self._sin_q])
        blank = norm == 0
        if np.any(blank):
            q[self._cos_q[blank]] = norm[blank] = 1.0
        q[self._cos_q] /= norm
        q[self._sin_q] /= norm
        return q, x[self.nq :]

    def _angles(self, q: np.ndarray) -> np.ndarray:
        if not self._cos_q.size:
            return q
        angles = np.empty(self.nv)
        angles[self._plain_v] = q[self._plain_q]
        angles[self._cont_v] = np.arctan2(q[self._sin_q], q[self._cos_q])
        return angles

    def _qdot(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        qdot = np.empty(self.nq)
        qdot[self._plain_q] = v[self._plain_v]
        omega = v[self._cont_v]
        qdot[self._cos_q] = -x[self._sin_q] * omega
        qdot[self._sin_q] = x[self._cos_q] * omega
        return qdot

    def _check_state(self, x, what: str = "x") -> np.ndarray:
        state = check_real_array(x, what, ndim=1)
        size = self.nq + self.nv
        if state.size != size:
            raise ArgumentError(
                f"{what} needs {size} entries (q: {self.nq}, v: {self.nv}) for "
                f"{self.name}, got {state.size}; build one with model.state(...)"
            )
        if self._cos_q.size:
            bad = np.hypot(state[self._cos_q], state[self._sin_q]) == 0
            if np.any(bad):
                raise self._no_angle(bad, what)
        return state

    def _check_plant_state(self, x: np.ndarray) -> None:
        """Refuse a plant state with a pair ``(0, 0)`` (zeros, the default
        initial state of a simulation): it would stay there, at no angle."""
        if self._cos_q.size:
            bad = np.hypot(x[self._cos_q], x[self._sin_q]) == 0
            if np.any(bad):
                raise self._no_angle(bad, "the plant's state")

    def _no_angle(self, bad: np.ndarray, what: str) -> ArgumentError:
        joint = self.joints[int(self._continuous_joints()[bad][0])]
        return ArgumentError(
            f"{what} holds (cos, sin) = (0, 0) for the continuous joint {joint!r} "
            f"of {self.name}, which is no angle (zeros are not a state of this "
            "robot: give the initial state or the operating point explicitly); "
            "give (cos theta, sin theta), e.g. with model.state(positions, "
            "velocities)"
        )

    def _continuous_joints(self) -> np.ndarray:
        return np.array(
            [j for j, c in enumerate(self.description.continuous) if c], int
        )

    def _check_vector(self, value, what: str, size: int) -> np.ndarray:
        vector = check_real_array(value, what, ndim=1)
        if vector.size != size:
            raise ArgumentError(f"{what} needs {size} entries, got {vector.size}")
        return vector

    def state(self, positions=None, velocities=None) -> np.ndarray:
        """The state for given joint positions and velocities.

        Parameters
        ----------
        positions : array_like, optional
            One per joint: angles (rad; any real for a continuous joint) or
            displacements (m); default zeros.
        velocities : array_like, optional
            One per joint; default zeros.

        Returns
        -------
        numpy.ndarray
            ``np.concatenate([q, v])`` with Pinocchio's ``q``.

        Raises
        ------
        ArgumentError, ArgumentTypeError
            For a wrong length or a non-finite value.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> kinova.state([0.0] * 6).round(3)  # (cos, sin) for continuous joints
        array([1., 0., 0., 0., 1., 0., 0., 1., 0., 0., 0., 0., 0., 0., 0.])
        """
        angles = (
            np.zeros(self.nv)
            if positions is None
            else self._check_vector(positions, "positions", self.nv)
        )
        rates = (
            np.zeros(self.nv)
            if velocities is None
            else self._check_vector(velocities, "velocities", self.nv)
        )
        q = np.empty(self.nq)
        q[self._plain_q] = angles[self._plain_v]
        q[self._cos_q] = np.cos(angles[self._cont_v])
        q[self._sin_q] = np.sin(angles[self._cont_v])
        return np.concatenate([q, rates])

    def positions(self, x) -> np.ndarray:
        """The joint positions (angles, displacements) of a state.

        Parameters
        ----------
        x : array_like
            A state ``[q, v]``.

        Returns
        -------
        numpy.ndarray
            One per joint (``atan2(sin, cos)`` for a continuous joint).

        Examples
        --------
        >>> import zdcontrol as zd
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> kinova.positions(kinova.state([3.0, 0.1, 0.2, -3.0, 0.3, 1.0])).round(6)
        array([ 3. ,  0.1,  0.2, -3. ,  0.3,  1. ])
        """
        q, _ = self._split(self._check_state(x))
        return self._angles(q)

    def sample_states(self, count: int = 16) -> np.ndarray:
        """Seeded configurations within the joint limits (in ``[-pi, pi]``), at rest.

        Parameters
        ----------
        count : int, default 16

        Returns
        -------
        numpy.ndarray
            Shape ``(count, nq + nv)``.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> zd.plants.from_urdf(zd.plants.example_urdf("ur5")).sample_states(2).shape
        (2, 12)
        """
        return np.array(self._sample_states(count))

    def _sample_states(self, count: int) -> list[np.ndarray]:
        rng = np.random.default_rng(_SEED)
        low, high = self.position_limits
        low = np.maximum(low, -math.pi)
        high = np.minimum(high, math.pi)
        return [self.state(rng.uniform(low, high)) for _ in range(count)]
