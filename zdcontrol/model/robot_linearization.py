"""The linearization of a robot model: exact Jacobians, ``StateSpace``, chart.

:class:`RobotLinearization` (a base of :class:`~zdcontrol.model.robot.RobotModel`)
gives the model interface's :meth:`~RobotLinearization.jacobians` from
Pinocchio's ABA derivatives, in the state ``[q, v]`` or in Pinocchio's
tangent coordinates (the joint angles instead of a continuous joint's
``(cos, sin)`` pair), the linearized plant as a ``control.StateSpace`` and
the block of the tangent coordinates about a state, for linear designs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import control as ct
import numpy as np

from ..base.validation import check_choice
from .robot_dynamics import PinocchioDynamics

__all__ = ["RobotLinearization"]


class RobotLinearization(PinocchioDynamics):
    """The linearization of a robot model (a base class).

    Reads the model's Pinocchio evaluations
    (:class:`~zdcontrol.model.robot_dynamics.PinocchioDynamics`), its
    coordinates, ``inputs``, ``state_names``, ``_names`` and ``with_params``.
    """

    inputs: tuple[str, ...]
    state_names: list[str]
    _names: Any
    with_params: Callable[[Any], Any]

    def jacobians(
        self, xeq=None, ueq=None, params=None, *, coordinates: str = "state"
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact Jacobians ``(A, B, C)`` at an operating point (ABA derivatives).

        ``coordinates="state"`` (the model interface's): the derivatives
        with respect to the state ``[q, v]`` itself (``nq + nv``). For a
        continuous joint the dynamics depend on its ``(cos, sin)`` pair
        through the angle ``theta = atan2(sin, cos)`` (the pair is
        normalized), and ``d(cos)/dt = -sin omega``, ``d(sin)/dt = cos omega``
        on the raw entries, so ``A`` has one eigenvalue 0 per continuous joint
        that no input moves (the pair's norm): design linear controllers in
        the tangent coordinates. ``coordinates="tangent"``: the
        derivatives with respect to ``(delta theta, delta v)`` (``2 nv``
        states, Pinocchio's tangent space: the joint angles instead of the
        ``(cos, sin)`` pairs). The two are the same when every joint is
        revolute or prismatic.

        Parameters
        ----------
        xeq : array_like, optional
            The state (default ``model.state()``: zero positions, at rest).
        ueq : array_like, optional
            The torques (default the torque that holds ``xeq`` with zero
            acceleration, ``RNEA(q, v, 0) + D v``: an equilibrium when ``v = 0``).
        params : mapping of str to float, optional
            ``{"payload": mass}``: the Jacobians of the arm carrying that
            payload (see :meth:`with_params`).
        coordinates : {"state", "tangent"}, default "state"
            With respect to which coordinates.

        Returns
        -------
        A, B, C : numpy.ndarray
            ``n x n``, ``n x nv``, ``p x n`` with ``n = nq + nv`` (state) or
            ``2 nv`` (tangent).

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> A, B, C = arm.jacobians(arm.state([0, -1, 1, 0, 1, 0]))
        >>> A.shape, B.shape, C.shape
        ((12, 12), (12, 6), (6, 12))
        """
        how = check_choice(coordinates, "coordinates", ("state", "tangent"))
        if params:
            return self.with_params(params).jacobians(xeq, ueq, coordinates=how)
        pin = self._pin
        x = self.state() if xeq is None else self._check_state(xeq, "xeq")
        q, v = self._split(x)
        model, data = self.pin_model, self._data()
        if ueq is None:
            u = pin.rnea(model, data, q, v, np.zeros(self.nv)) + self._damping * v
        else:
            u = self._check_vector(ueq, "ueq", self.nv)
        dq, dv, minv = pin.computeABADerivatives(
            model, data, q, v, u - self._damping * v
        )
        minv = np.triu(minv) + np.triu(minv, 1).T
        n = self.nv
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = dq
        A[n:, n:] = dv - minv * self._damping
        B = np.vstack([np.zeros((n, n)), minv])
        out = np.eye(n) if self._frame_id is None else self._kinematics(x).jacobian
        C = np.hstack([out, np.zeros((out.shape[0], n))])
        if how == "tangent" or not self._cos_q.size:
            return A, B, C
        return self._in_state_coordinates(x, A, B, C)

    def _in_state_coordinates(self, x, A, B, C):
        """The tangent Jacobians ``(A, B, C)`` carried to the state ``[q, v]``.

        ``theta(q)`` has the derivative ``T`` (``nv x nq``: 1 for a plain
        joint, ``(-sin, cos) / (cos^2 + sin^2)`` for a pair), so the
        accelerations' rows are ``A_t T`` and ``C = C_t T``; the rows of
        ``dq/dt`` are differentiated on the raw entries of ``x``.
        """
        n, nq, nv = self.nstates, self.nq, self.nv
        c, s_ = x[self._cos_q], x[self._sin_q]
        r2 = c**2 + s_**2
        T = np.zeros((nv, nq))
        T[self._plain_v, self._plain_q] = 1.0
        T[self._cont_v, self._cos_q] = -s_ / r2
        T[self._cont_v, self._sin_q] = c / r2
        chart = np.zeros((2 * nv, n))  # d(theta, v) / d(q, v)
        chart[:nv, :nq] = T
        chart[nv:, nq:] = np.eye(nv)
        omega = x[nq:][self._cont_v]
        Ax = np.zeros((n, n))
        Ax[self._plain_q, nq + self._plain_v] = 1.0
        Ax[self._cos_q, self._sin_q] = -omega
        Ax[self._cos_q, nq + self._cont_v] = -s_
        Ax[self._sin_q, self._cos_q] = omega
        Ax[self._sin_q, nq + self._cont_v] = c
        Ax[nq:] = A[nv:] @ chart
        Bx = np.vstack([np.zeros((nq, nv)), B[nv:]])
        return Ax, Bx, C @ chart

    def linearize(
        self, xeq=None, ueq=None, *, name: str | None = None
    ) -> ct.StateSpace:
        """The linearized plant (tangent coordinates) as a ``control.StateSpace``.

        The states are the joint angles and velocities (``2 nv``, see
        :meth:`jacobians` with ``coordinates="tangent"``).

        Parameters
        ----------
        xeq, ueq : array_like, optional
            The operating point, as in :meth:`jacobians`.
        name : str, optional
            System name (default ``"<model name>_linearized"``).

        Returns
        -------
        control.StateSpace
            States named after the joint coordinates (the joint identifier for
            a continuous joint's angle), the model's inputs and outputs.

        Examples
        --------
        >>> import zdcontrol as zd
        >>> arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
        >>> sys = arm.linearize(arm.state([0, -1, 1, 0, 1, 0]))
        >>> sys.nstates, sys.input_labels[0]
        (12, 'tau_shoulder_pan_joint')
        """
        A, B, C = self.jacobians(xeq, ueq, coordinates="tangent")
        positions = [
            name_.removesuffix("_cos")
            for name_ in self._names.positions
            if not name_.endswith("_sin")
        ]
        return ct.ss(
            A,
            B,
            C,
            np.zeros((C.shape[0], self.nv)),
            states=[*positions, *self._names.velocities],
            inputs=list(self.inputs),
            outputs=list(self.output_names),
            name=name or f"{self.name}_linearized",
        )

    def tangent_chart(self, xeq) -> ct.NonlinearIOSystem | None:
        """The tangent coordinates about a state, as a python-control block.

        For a linear design in tangent coordinates (``2 nv`` states, the
        ones of :meth:`linearize`): the block reads the model's states and
        outputs ``t[0] .. t[2nv-1]``, the joint angles ``theta_eq +
        difference(q_eq, q)`` (Pinocchio's ``difference``: a continuous
        joint's angle is taken within pi of its angle at ``xeq``, so a turn
        does not jump) and the velocities. None when every joint is revolute
        or prismatic (the state is its own tangent coordinates).

        Parameters
        ----------
        xeq : array_like
            The state the chart is centred on.

        Returns
        -------
        control.NonlinearIOSystem or None

        Examples
        --------
        >>> import numpy as np, zdcontrol as zd
        >>> kinova = zd.plants.from_urdf(zd.plants.example_urdf("kinova"))
        >>> x0 = kinova.state([3.0, 2.5, 1.0, 0.0, 0.5, 0.0])
        >>> chart = kinova.tangent_chart(x0)
        >>> x = kinova.state([-3.0, 2.5, 1.0, 0.0, 0.5, 0.0])  # 2 pi - 6 rad on
        >>> t = chart.output(0, [], x)
        >>> round(float(t[0]), 6), chart.ninputs, chart.noutputs
        (3.283185, 15, 12)
        """
        if not self._cos_q.size:
            return None
        pin, model = self._pin, self.pin_model
        x0 = self._check_state(xeq, "xeq")
        q0, _ = self._split(x0)
        angles0 = self._angles(q0)

        def output(t, x, u, params):
            q, v = self._split(np.asarray(u, dtype=float))
            return np.concatenate([angles0 + pin.difference(model, q0, q), v])

        return ct.nlsys(
            None,
            output,
            inputs=list(self.state_names),
            outputs=[f"t[{k}]" for k in range(2 * self.nv)],
            name=f"{self.name}_chart",
        )
