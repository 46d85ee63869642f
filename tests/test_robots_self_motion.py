"""The self-motion of a redundant arm under the torque-space laws (ZGD, ZG, RZD).

Expected values come from Pinocchio directly (ABA, the frame Jacobian and its
classical acceleration), scipy's null-space basis and a hand derivation: on a
hold with zero task error, ``J v = 0`` and the damped null-space acceleration
``-k v`` give ``d|v|^2/dt = -2 k |v|^2`` (the term ``-J^+ Jdot v`` is
orthogonal to ``v``, since ``v^T J^+ = (J v)^T (J J^T)^-1 = 0``), so the
joint speed is ``|v0| exp(-k t)``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sl

import zdcontrol as zd

LAM, K = 10.0, 2.0
TOOL = "panda_hand_tcp"


@pytest.fixture(scope="module")
def panda():
    from zdcontrol.analysis.robot_study import PANDA_HOME, PANDA_JOINTS

    arm = zd.plants.from_urdf(
        zd.plants.example_urdf("panda"),
        frame=TOOL,
        joints=list(PANDA_JOINTS),
        null_damping=K,
    )
    return arm, np.array(PANDA_HOME)


def _frame(arm, q, v):
    """``(y, J, Jdot v)`` of the tool from Pinocchio, in the world frame."""
    model = arm.pin_model
    data = model.createData()
    fid = model.getFrameId(TOOL)
    world = pin.LOCAL_WORLD_ALIGNED
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    y = pin.updateFramePlacement(model, data, fid).translation.copy()
    bias = pin.getFrameClassicalAcceleration(model, data, fid, world).linear.copy()
    J = pin.computeFrameJacobian(model, data, q, fid, world)[:3]
    return y, J, bias


def _laws(arm):
    return {
        "zgd": zd.zgd_controller(arm, LAM, eta=2e3),
        "zg": zd.zg_controller(arm, LAM, eta=2e3, delta=1e-3),
        "rzd": zd.regularized_zd_controller(arm, LAM, epsilon=1e-3),
    }


@pytest.mark.parametrize("law", ["zgd", "zg", "rzd"])
def test_the_command_keeps_the_task_acceleration_and_damps_the_self_motion(panda, law):
    arm, home = panda
    ctrl = _laws(arm)[law]
    rng = np.random.default_rng(7)
    model = arm.pin_model
    for _ in range(3):
        q = home + rng.uniform(-0.3, 0.3, 7)
        v = rng.uniform(-0.5, 0.5, 7)
        y, J, bias = _frame(arm, q, v)
        yd = y + rng.uniform(-0.05, 0.05, 3)
        refs = np.concatenate([[c, 0.0, 0.0] for c in yd])
        own = rng.uniform(-5.0, 5.0, ctrl.nstates)
        u = np.asarray(ctrl.output(0.0, own, np.concatenate([q, v, refs])))
        friction = model.damping * v  # the URDF's joint damping, in the plant
        a = pin.aba(model, model.createData(), q, v, u - friction)
        null = sl.null_space(J)
        assert null.shape == (7, 4)
        # the self-motion decelerates at the rate K
        np.testing.assert_allclose(null.T @ a, -K * (null.T @ v), atol=1e-9)
        # the task acceleration is the law's torque-space one: drift + A u_law
        minv = pin.computeMinverse(model, model.createData(), q)
        minv = np.triu(minv) + np.triu(minv, 1).T
        A = J @ minv
        drift = J @ pin.aba(model, model.createData(), q, v, -friction) + bias
        if law == "rzd":
            residual = drift + 2 * LAM * (J @ v) + LAM**2 * (y - yd)
            u_law = -A.T @ np.linalg.solve(A @ A.T + 1e-3 * np.eye(3), residual)
        elif law == "zgd":
            u_law = own
        else:
            continue  # the blend of ZG: the null-space part above is its check
        np.testing.assert_allclose(J @ a + bias, drift + A @ u_law, atol=1e-8)


@pytest.mark.parametrize("law", ["zd", "zgd", "rzd"])
def test_a_self_motion_on_a_hold_decays_at_the_null_damping_rate(panda, law):
    arm, home = panda
    _, J, _ = _frame(arm, home, np.zeros(7))
    v0 = 0.5 * sl.null_space(J)[:, 0]
    x0 = arm.state(home, v0)
    ctrl = zd.zd_controller(arm, LAM) if law == "zd" else _laws(arm)[law]
    if law == "zgd":  # its torque state starts at the exact hold torque
        x0 = np.concatenate([x0, arm.inverse_dynamics(x0, np.zeros(3), null_damping=K)])
    y0 = arm.output(arm.state(home))
    loop = zd.closed_loop(arm, ctrl, zd.reference([repr(float(c)) for c in y0], 2))
    t = np.linspace(0.0, 2.0, 41)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, t, X0=x0, rtol=1e-8, atol=1e-10)
    speed = np.linalg.norm(resp.states[7:14], axis=0)
    tol = {"zd": 1e-6, "zgd": 1e-5, "rzd": 1e-3}[law]
    np.testing.assert_allclose(speed, 0.5 * np.exp(-K * t), rtol=tol)
    errors = np.array(
        [resp.outputs[loop.output_labels.index(f"e{i}")] for i in (1, 2, 3)]
    )
    assert np.abs(errors).max() < {"zd": 1e-9, "zgd": 1e-5, "rzd": 1e-3}[law]


def test_the_normal_equations_and_the_svd_give_the_same_damped_torque(
    panda, monkeypatch
):
    """The projector's two solves agree where both apply (well conditioned ``J``)."""
    from zdcontrol.model import robot_dynamics

    arm, home = panda
    rng = np.random.default_rng(11)
    states = [
        arm.state(home + rng.uniform(-1.0, 1.0, 7), rng.uniform(-1.0, 1.0, 7))
        for _ in range(20)
    ]
    torques = [rng.uniform(-20.0, 20.0, 7) for _ in states]

    def damped(well):
        monkeypatch.setattr(robot_dynamics, "_WELL", well)
        return [
            arm._damp_self_motion(x, u, K) for x, u in zip(states, torques, strict=True)
        ]

    for cholesky, svd in zip(damped(0.0), damped(np.inf), strict=True):
        np.testing.assert_allclose(cholesky, svd, rtol=1e-12, atol=1e-11)
