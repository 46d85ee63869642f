"""The Panda study (zd.panda_study) and the payload parameter of a robot model.

Expected values are independent of the study's code: the error ODE's closed
form ``e(t) = (e0 + (de0 + lam e0) t) exp(-lam t)``, and the steady states of
computed torque designed on the nominal arm. At a held pose ``q`` the
nominal law gives ``tau = g(q) - lam^2 M(q) e``; a plant carrying a point mass
``m`` at the flange needs ``g(q) + m g0 J_z(q)^T`` (``J_z`` the vertical row of
the flange's Jacobian, from Pinocchio's ``computeFrameJacobian``), so the
error settles where ``lam^2 M(q) e = -m g0 J_z(q)^T``; a torque step ``d``
settles at ``lam^2 M(q) e = d``.
"""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pinocchio as pin
import pytest

import zdcontrol as zd
from zdcontrol.analysis.robot_study import (
    PANDA_FLANGE,
    PANDA_HOME,
    panda_model,
    panda_scenarios,
)

LAM = 10.0
G0 = 9.81


def _study(space="joint", **options):
    responses: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        table = zd.panda_study(
            space, controllers=["ZD"], responses=responses, **options
        )
    return table, responses


def _errors(resp, p):
    return np.vstack([resp.outputs[f"e{i}"] for i in range(1, p + 1)])


def _flange_weight(model, q, mass):
    """``m g0 J_z(q)^T``: the payload's gravity torque, from the flange Jacobian."""
    pm = model.pin_model
    fid = pm.getFrameId(PANDA_FLANGE)
    J = pin.computeFrameJacobian(
        pm, pm.createData(), q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    )
    return mass * G0 * J[2]


def _steady(model, torque_of):
    """The held-pose error: ``lam^2 M(q) e = torque_of(q)``, ``q = home + e``."""
    home = np.array(PANDA_HOME)
    e = np.zeros(7)
    for _ in range(30):
        q = home + e
        M = model.mass_matrix(model.state(q))
        e = np.linalg.solve(LAM**2 * M, torque_of(q))
    return e


@pytest.fixture(scope="module")
def held():
    """The joint-space study holding the start pose (amplitude 0) for 3 s."""
    return _study(amplitude=0.0, t_final=3.0, payload=1.0, disturbance=1.0)


def test_a_payload_leaves_the_gravity_error_of_computed_torque(held):
    table, responses = held
    assert table.status.tolist() == ["ok"] * 4
    model = panda_model()
    expected = _steady(model, lambda q: -_flange_weight(model, q, 1.0))
    final = _errors(responses["ZD", "payload"], 7)[:, -1]
    np.testing.assert_allclose(final, expected, rtol=1e-5, atol=1e-9)
    # the arm sags: the shoulder (joint 2) and the elbow (joint 4) errors are
    # of the sign of -M^-1 J_z^T, about 1/lam^2 of the payload's weight
    assert np.linalg.norm(final) > 1e-3
    hold = _errors(responses["ZD", "hold"], 7)
    assert np.max(np.abs(hold)) < 1e-9  # the nominal plant: nothing moves


def test_a_torque_step_leaves_m_inverse_d_over_lambda_squared(held):
    _, responses = held
    model = panda_model()
    d = np.array([1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    expected = _steady(model, lambda q: d)
    final = _errors(responses["ZD", "disturbance"], 7)[:, -1]
    np.testing.assert_allclose(final, expected, rtol=1e-5, atol=1e-9)


def test_zero_payload_gives_the_nominal_closed_form():
    table, responses = _study(amplitude=0.2, t_final=1.0, payload=0.0)
    assert table.status.tolist() == ["ok"] * 4
    resp = responses["ZD", "payload"]
    t = resp.time
    errors = _errors(resp, 7)
    for j in range(7):
        de0 = -0.2 * (j + 1) / 2  # at rest on the path's start, yd' = 0.2 (j+1)/2
        closed = de0 * t * np.exp(-LAM * t)
        np.testing.assert_allclose(errors[j], closed, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(errors, _errors(responses["ZD", "path"], 7))
    row = table.set_index("scenario").loc["payload"]
    assert row["max_error"] == pytest.approx(
        max(np.max(np.abs(errors[j][t >= 0.5])) for j in range(7)), rel=1e-12
    )


def test_the_task_space_study_follows_the_closed_form():
    table, responses = _study("task", t_final=1.0)
    assert table.status.tolist() == ["ok"] * 4
    assert {"max_error[3]", "peak_u[7]"} <= set(table.columns)
    resp = responses["ZD", "path"]
    t = resp.time
    rate = np.array([0.0, -0.05, 0.0])  # the circle starts at the hand, yd' = (0, a, 0)
    errors = _errors(resp, 3)
    for i in range(3):
        closed = rate[i] * t * np.exp(-LAM * t)
        np.testing.assert_allclose(errors[i], closed, rtol=0, atol=1e-6)
    payload = _errors(responses["ZD", "payload"], 3)
    assert np.max(np.abs(payload[2])) > 1e-3  # the hand sags under 1 kg


def test_the_regularized_zd_holds_the_panda_in_task_space():
    # before the torque-space laws damped the self-motion, these runs diverged
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        table = zd.panda_study("task", controllers=["RZD"], t_final=1.0)
    assert table.status.tolist() == ["ok"] * 4
    error = table.set_index("scenario")["max_error"]
    # epsilon = 1e-3 lets the hand off by eps (A A^T + eps I)^-1 drift: < 1 mm
    assert error["hold"] < 1e-3 and error["path"] < 1e-3


def test_a_payload_adds_its_weight_to_the_gravity_torque():
    arm = panda_model()
    heavy = arm.with_params({"payload": 1.5})
    assert heavy.param_values == {"payload": 1.5} and arm.param_values == {
        "payload": 0.0
    }
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = np.array(PANDA_HOME) + rng.uniform(-0.5, 0.5, 7)
        x = arm.state(q)
        gap = heavy.gravity_torque(x) - arm.gravity_torque(x)
        np.testing.assert_allclose(gap, _flange_weight(arm, q, 1.5), atol=1e-12)
    again = pickle.loads(pickle.dumps(heavy))
    x = arm.state(PANDA_HOME)
    np.testing.assert_array_equal(again.gravity_torque(x), heavy.gravity_torque(x))
    block = arm.to_iosys(params={"payload": 1.5})
    hold = heavy.gravity_torque(x)
    np.testing.assert_allclose(block.updfcn(0, x, hold, {}), 0, atol=1e-9)
    A_heavy, _, _ = arm.jacobians(x, params={"payload": 1.5})
    np.testing.assert_array_equal(A_heavy, heavy.jacobians(x)[0])


def test_bad_study_and_payload_inputs():
    arm = panda_model()
    with pytest.raises(zd.ArgumentError, match="choose among"):
        zd.panda_study(controllers=["ZD", "MPC"])
    with pytest.raises(zd.ArgumentError, match="space"):
        zd.panda_study("cartesian")
    with pytest.raises(zd.ArgumentError, match="payload"):
        arm.with_params({"payload": -1.0})
    with pytest.raises(zd.ArgumentError, match="mass"):
        arm.with_params({"mass": 1.0})
    urdf, joints = zd.plants.example_urdf("panda"), list(arm.joints)
    with pytest.raises(zd.ArgumentError, match="fixed base"):
        zd.plants.from_urdf(urdf, joints=joints, payload_frame="panda_link0")
    with pytest.raises(zd.ArgumentError, match="no frame"):
        zd.plants.from_urdf(urdf, joints=joints, payload_frame="flange")
    with pytest.raises(zd.ArgumentError, match="Panda"):
        panda_scenarios(zd.plants.from_urdf(zd.plants.example_urdf("ur5")))
    with pytest.raises(zd.ArgumentTypeError, match="initial_state"):
        zd.Scenario("s", "sin(t)", initial_state=[0.0, 1.0])
    with pytest.raises(zd.ArgumentError, match="initial_state"):
        zd.Scenario("s", "sin(t)", sample_time=1e-3, initial_state={"x1": 0.1})
