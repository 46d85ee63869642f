"""Continuous joints (``nq != nv``): Jacobians, design core, LQR in tangent space.

The arm (written here): a continuous yaw joint, a revolute shoulder pitch and
a continuous wrist roll, so ``nq = 5``, ``nv = 3``. Expected values come from a
second method (central differences of the model's own dynamics and outputs,
``control.lqr`` on the tangent linearization) and from the error ODE's closed
form ``e(t) = (e0 + (de0 + lam e0) t) exp(-lam t)``.
"""

from __future__ import annotations

import warnings

import control as ct
import numpy as np
import pytest
from robot_urdfs import write, yaw_pitch_roll

import zdcontrol as zd

LAM = 8.0


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    path = write(tmp_path_factory.mktemp("urdf"), "ypr", yaw_pitch_roll())
    return zd.plants.from_urdf(path), zd.plants.from_urdf(path, frame="hand")


Q0 = np.array([2.9, -0.4, 1.2])  # the yaw joint near pi: its (cos, sin) near (-1, 0)
V0 = np.array([0.3, -0.2, 0.5])


def _central(f, x, h=1e-6):
    columns = []
    for k in range(x.size):
        dx = np.zeros(x.size)
        dx[k] = h
        columns.append((f(x + dx) - f(x - dx)) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("which", [0, 1], ids=["joints", "frame"])
def test_state_jacobians_are_the_derivatives_of_the_state_equations(arm, which):
    model = arm[which]
    assert (model.nq, model.nv) == (5, 3)
    x = model.state(Q0, V0)
    u = np.array([1.0, -2.0, 0.5])
    A, B, C = model.jacobians(x, u)
    assert A.shape == (8, 8) and B.shape == (8, 3) and C.shape == (model.noutputs, 8)
    np.testing.assert_allclose(
        A, _central(lambda z: model.dynamics(z, u), x), atol=1e-6
    )
    np.testing.assert_allclose(
        B, _central(lambda w: model.dynamics(x, w), u), atol=1e-6
    )
    np.testing.assert_allclose(C, _central(model.output, x), atol=1e-7)


def test_tangent_jacobians_differentiate_along_the_angles(arm):
    model = arm[0]
    u = np.array([1.0, -2.0, 0.5])
    tangent = np.concatenate([Q0, V0])

    def rates(t):  # d/dt (theta, v) as a function of (theta, v)
        x = model.state(t[:3], t[3:])
        return np.concatenate([t[3:], model.dynamics(x, u)[model.nq :]])

    x = model.state(Q0, V0)
    A, B, C = model.jacobians(x, u, coordinates="tangent")
    np.testing.assert_allclose(A, _central(rates, tangent), atol=1e-6)
    np.testing.assert_allclose(B[3:], np.linalg.inv(model.mass_matrix(x)), atol=1e-12)
    np.testing.assert_allclose(C, np.hstack([np.eye(3), np.zeros((3, 3))]))
    lin = model.linearize(model.state(Q0, V0), u)
    assert lin.state_labels == ["yaw", "pitch", "roll", "dyaw", "dpitch", "droll"]


def test_joint_space_zd_follows_the_closed_form(arm):
    model = arm[0]
    assert model.vector_relative_degree().degrees == (2, 2, 2)
    offsets = np.array([0.04, -0.03, 0.05])
    paths = [f"{q:.17g} + 0.2*sin(t)" for q in Q0 - offsets]
    loop = zd.closed_loop(model, zd.zd_controller(model, LAM), zd.reference(paths, 2))
    T = np.linspace(0, 1, 41)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        warnings.simplefilter("error", RuntimeWarning)  # no NaN in any pass
        resp = zd.simulate(
            loop, T, initial_state=model.state(Q0, V0), rtol=1e-11, atol=1e-12
        )
    for j in range(3):
        closed = (offsets[j] + (V0[j] - 0.2 + LAM * offsets[j]) * T) * np.exp(-LAM * T)
        np.testing.assert_allclose(resp.outputs[f"e{j + 1}"], closed, atol=1e-8)


def test_lqr_designs_in_tangent_coordinates_and_holds_the_pose(arm):
    model = arm[0]
    x0 = model.state(Q0)
    lqr = zd.lqr_tracker(model, xeq=x0)
    A, B, C = model.jacobians(x0, coordinates="tangent")
    Q = np.zeros((9, 9))
    Q[:6, :6] = 1e3 * C.T @ C + 1e-2 * np.eye(6)
    Q[:6, :6] = (Q[:6, :6] + Q[:6, :6].T) / 2
    Q[6:, 6:] = 1e5 * np.eye(3)
    K, _, _ = ct.lqr(ct.ss(A, B, np.eye(6), 0), Q, np.eye(3), integral_action=C)
    np.testing.assert_allclose(lqr.K, K, rtol=1e-8, atol=1e-8)
    target = Q0 + np.array([0.05, -0.04, 0.03])
    hold = zd.reference([f"{q:.17g} + 0*t" for q in target], 2)
    loop = zd.closed_loop(model, lqr, hold)
    start = np.concatenate([x0, np.zeros(loop.nstates - x0.size)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, [0, 4, 8], initial_state=start, rtol=1e-10)
    errors = [resp.outputs[f"e{j}"] for j in (1, 2, 3)]
    np.testing.assert_allclose([e[0] for e in errors], Q0 - target, atol=1e-12)
    assert max(abs(e[-1]) for e in errors) < 1e-4


def test_the_chart_takes_angles_within_pi_of_the_pose(arm):
    model = arm[0]
    chart = model.tangent_chart(model.state(Q0))
    turned = model.state([-3.0, -0.4, 1.2])  # yaw 2 pi - 3 rad past pi
    t = chart.output(0, [], turned)
    np.testing.assert_allclose(t[:3], [2 * np.pi - 3.0, -0.4, 1.2], atol=1e-12)
    assert arm[0].tangent_chart is not None
    revolute = zd.plants.from_urdf(zd.plants.example_urdf("ur5"))
    assert revolute.tangent_chart(revolute.state()) is None


def test_zeros_are_no_state_of_a_continuous_arm(arm):
    model = arm[0]
    loop = zd.closed_loop(
        model, zd.zd_controller(model, LAM), zd.reference(["0*t"] * 3, 2)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        with pytest.raises(zd.SimulationError, match=r"\(cos, sin\) = \(0, 0\).*'yaw'"):
            zd.simulate(loop, [0, 0.1])
    with pytest.raises(zd.ArgumentError, match="operating point explicitly"):
        zd.lqr_tracker(model)


def test_lqr_on_a_frame_that_cannot_move_in_3d_is_refused(arm):
    """The hand's origin is on the roll axis: J has rank 2 at every pose.

    Neither reference map exists (T and [[A, B], [C, 0]] are singular):
    a DesignError names the problem, never numpy's LinAlgError (without
    integral action, whose integrators of an unreachable error direction
    make the LQR problem itself unsolvable, also a DesignError).
    """
    model = arm[1]
    x0 = model.state(Q0)
    assert model.conditioning(x0).rank == 2
    with pytest.raises(zd.DesignError, match=r"singular at the operating point.*xeq"):
        zd.lqr_tracker(model, xeq=x0, feedforward="flat", integral_action=False)
    for mode in ("auto", "static"):
        with pytest.raises(zd.DesignError, match=r"zero at s = 0.*condition number"):
            zd.lqr_tracker(model, xeq=x0, feedforward=mode, integral_action=False)
    with pytest.raises(zd.DesignError):
        zd.lqr_tracker(model, xeq=x0)
