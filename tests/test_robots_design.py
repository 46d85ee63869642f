"""Robot models through the one design core: ZD, ZGD, the robust family, closed_loop.

Expected values are closed forms of the error ODE (``e'' + 2 lam e' + lam^2 e
= 0``: ``e(t) = (e0 + (de0 + lam e0) t) exp(-lam t)``), the symbolic two-link
arm of ``zd.plants``, and Pinocchio's own kinematics.
"""

from __future__ import annotations

import math
import re
import warnings

import control as ct
import numpy as np
import pytest
from robot_urdfs import joint, link, planar_two_link, robot, write

import zdcontrol as zd

LAM = 10.0
UR5_WRIST = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"]


def _closed_form(e0, de0, t, lam=LAM):
    return (e0 + (de0 + lam * e0) * t) * np.exp(-lam * t)


def _signals(loop, resp, prefix):
    """The loop outputs ``<prefix>1, <prefix>2, ...`` (``tau_*`` for the torques)."""
    pattern = re.compile(r"tau_\w+" if prefix == "tau" else rf"{prefix}\d+")
    rows = [i for i, n in enumerate(loop.output_labels) if pattern.fullmatch(n)]
    assert rows
    return resp.outputs[rows]


def test_joint_space_zd_on_the_xarm7_follows_each_joints_closed_form():
    arm = zd.plants.from_urdf(zd.plants.example_urdf("xarm7"))
    assert arm.vector_relative_degree().case == 1
    q0 = np.array([0.1, 0.3, -0.2, 1.0, 0.2, 0.5, -0.3])
    offsets = np.array([0.05, -0.04, 0.03, -0.02, 0.06, -0.05, 0.04])
    rates = np.array([0.1, -0.2, 0.0, 0.3, -0.1, 0.2, 0.1])
    paths = [f"{q:.17g} + 0.2*sin({k + 1}*t/2)" for k, q in enumerate(q0 - offsets)]
    ctrl = zd.zd_controller(arm, LAM)
    loop = zd.closed_loop(arm, ctrl, zd.reference(paths, 2))
    T = np.linspace(0, 1.0, 51)
    x0 = arm.state(q0, rates)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, T, X0=x0, rtol=1e-11, atol=1e-12)
    errors = _signals(loop, resp, "e")
    for j in range(7):
        de0 = rates[j] - 0.1 * (j + 1)  # d/dt 0.2 sin((j+1) t / 2) at 0
        expected = _closed_form(offsets[j], de0, T)
        np.testing.assert_allclose(errors[j], expected, rtol=0, atol=1e-8)


def _fk_point(model, q):
    x = model.state(q)
    return model.output(x)


def test_task_space_zd_on_the_ur5_tool_follows_the_closed_form():
    arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
    vrd = arm.vector_relative_degree()
    assert vrd.degrees == (2, 2, 2) and vrd.case == 2
    q0 = np.array([0.2, -1.0, 1.2, -0.5, 1.1, 0.3])
    x0 = arm.state(q0, [0.1, 0.0, -0.1, 0.2, 0.0, 0.1])
    p0 = _fk_point(arm, q0)
    e0 = np.array([0.01, -0.02, 0.015])
    c = p0 - e0
    paths = [
        f"{c[0]:.17g} + 0.05*cos(2*t) - 0.05",
        f"{c[1]:.17g} + 0.05*sin(2*t)",
        f"{c[2]:.17g} + 0*t",
    ]
    ref_rate = np.array([0.0, 0.1, 0.0])
    with pytest.warns(zd.DBZWarning, match="kinematic singularities"):
        ctrl = zd.zd_controller(arm, LAM)
    loop = zd.closed_loop(arm, ctrl, zd.reference(paths, 2))
    T = np.linspace(0, 1.0, 51)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, T, X0=x0, rtol=1e-10, atol=1e-12)
    errors = _signals(loop, resp, "e")
    de0 = arm.chain(x0)[:, 1] - ref_rate
    for i in range(3):
        expected = _closed_form(e0[i], de0[i], T)
        np.testing.assert_allclose(errors[i], expected, rtol=0, atol=1e-6)


def test_planar_urdf_and_two_link_arm_give_the_same_closed_loop(tmp_path):
    urdf = zd.plants.from_urdf(write(tmp_path, "planar", planar_two_link()))
    sym = zd.plants.two_link_arm()
    ref = zd.reference(["0.3*sin(t)", "0.2*cos(2*t)"], 2)
    T = np.linspace(0, 2.0, 41)
    runs = []
    for model in (urdf, sym):
        for make in (
            lambda m: zd.zd_controller(m, LAM),
            lambda m: zd.zgd_controller(m, LAM, eta=50.0),
        ):
            loop = zd.closed_loop(model, make(model), ref)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", zd.FallbackWarning)
                resp = zd.simulate(
                    loop, T, X0={"q1": 0.4, "dq2": 0.2}, rtol=1e-11, atol=1e-12
                )
            runs.append(_signals(loop, resp, "y"))
    np.testing.assert_allclose(runs[0], runs[2], rtol=0, atol=1e-9)
    np.testing.assert_allclose(runs[1], runs[3], rtol=0, atol=1e-9)


class _JointPathInTaskSpace:
    """A Cartesian reference: the frame's path for a smooth joint path ``q_d(t)``.

    ``p = FK(q_d)``, ``dp = J dq_d``, ``ddp = J ddq_d + Jdot dq_d`` from
    Pinocchio (the model's chain at the state ``(q_d, dq_d)`` and its drift
    plus ``A`` times the computed torque of ``ddq_d``).
    """

    def __init__(self, model, q0, rate):
        self.model, self.q0, self.rate = model, np.asarray(q0), np.asarray(rate)
        self.joint = zd.plants.from_urdf(
            zd.plants.example_urdf("ur5"), joints=UR5_WRIST
        )

    def values(self, t):
        x = self.model.state(self.q0 + self.rate * t, self.rate)
        chain = self.model.chain(x)
        terms = self.model.design_terms(x)
        tau = self.joint.inverse_dynamics(x, np.zeros(3))
        ddp = terms.drift + terms.decoupling @ tau
        return np.column_stack([chain, ddp])

    def block(self):
        p = self.model.noutputs
        names = [f"yd{i + 1}[{k}]" for i in range(p) for k in range(3)]
        return ct.nlsys(
            None,
            lambda t, x, u, params: self.values(t).ravel(),
            inputs=0,
            outputs=names,
            name="ref",
        )


@pytest.fixture(scope="module")
def elbow():
    """The UR5's first three joints moving its wrist, and a path that
    stretches the elbow (elbow angle ``0.3 - 0.6 t``: zero at ``t = 0.5``)."""
    model = zd.plants.from_urdf(
        zd.plants.example_urdf("ur5"), frame="wrist_1_link", joints=UR5_WRIST
    )
    path = _JointPathInTaskSpace(model, [0.1, -1.2, 0.3], [0.2, 0.1, -0.6])
    return model, path


def test_the_rank_verdict_is_relative_and_matches_where_the_exact_solve_refuses(
    elbow,
):
    model, _ = elbow
    # the smallest singular value of J falls as sin(elbow angle): 1e-11 is not rank 3
    for angle, rank in [(1e-3, 3), (1e-6, 3), (1e-9, 2), (1e-11, 2), (0.0, 2)]:
        x = model.state([0.0, -1.0, angle])
        verdict = model.conditioning(x)
        assert verdict.rank == rank, angle
        try:
            model.inverse_dynamics(x, np.zeros(3))
            refused = False
        except zd.SingularityError:
            refused = True
        assert refused == (rank == 2), angle
    x = model.state([0.0, -1.0, 1e-11])
    assert "rank 2 < 3" in model.conditioning(x).statement


def test_a_path_through_the_stretched_elbow_trips_zd_with_time_and_state(elbow):
    model, path = elbow
    with pytest.warns(zd.DBZWarning):
        ctrl = zd.zd_controller(model, LAM)
    loop = zd.closed_loop(model, ctrl, path.block())
    x0 = model.state([0.1, -1.2, 0.3], [0.2, 0.1, -0.6])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        with pytest.raises(zd.SingularityError) as info:
            zd.simulate(loop, np.linspace(0, 1, 21), X0=x0, rtol=1e-9, atol=1e-11)
    err = info.value
    assert 0.3 < err.t < 0.5 + 1e-6
    assert err.x.shape == (6,)
    elbow_angle = err.x[2]
    assert abs(elbow_angle) < 0.2
    assert (
        model.conditioning(err.x).singular_values[-1]
        < 0.1 * (model.conditioning(x0).singular_values[-1])
    )


@pytest.mark.parametrize(
    "make",
    [
        lambda m: zd.zgd_controller(m, LAM, eta=2e3),
        lambda m: zd.zg_controller(m, LAM, eta=2e3, delta=0.05),
        lambda m: zd.regularized_zd_controller(m, LAM, epsilon=1e-3),
    ],
    ids=["zgd", "zg", "regularized"],
)
def test_zgd_zg_and_regularized_zd_pass_the_stretched_elbow(elbow, make):
    model, path = elbow
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = make(model)
    loop = zd.closed_loop(model, ctrl, path.block())
    x0 = model.state([0.1, -1.2, 0.3], [0.2, 0.1, -0.6])
    x0 = np.concatenate([x0, np.zeros(loop.nstates - x0.size)])
    T = np.linspace(0, 1, 21)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, T, X0=x0, rtol=1e-8, atol=1e-10)
    torques = _signals(loop, resp, "tau")
    assert np.all(np.isfinite(torques))
    assert np.max(np.abs(torques)) < 500.0
    errors = _signals(loop, resp, "e")
    assert np.max(np.abs(errors)) < 0.05
    assert math.isclose(resp.time[-1], 1.0)


def _ball_arm(tmp_path):
    """Yaw, shoulder and elbow pitch, links 0.4 and 0.3 m, no offsets: the
    tool reaches the shell 0.1 <= |p - s| <= 0.7 about the shoulder s."""
    inertia = (0.01, 0.0, 0.0, 0.01, 0.0, 0.01)
    text = robot(
        "ball",
        link("base", 1.0, (0, 0, 0.05), inertia),
        link("turret", 1.0, (0, 0, 0.1), inertia),
        link("upper", 1.0, (0.2, 0, 0), inertia),
        link("fore", 1.0, (0.15, 0, 0), inertia),
        link("tool"),
        joint("yaw", "revolute", "base", "turret", axis=(0, 0, 1)),
        joint("pitch", "revolute", "turret", "upper", xyz=(0, 0, 0.3), axis=(0, 1, 0)),
        joint("elbow", "revolute", "upper", "fore", xyz=(0.4, 0, 0), axis=(0, 1, 0)),
        joint("tool_joint", "fixed", "fore", "tool", xyz=(0.3, 0, 0)),
    )
    return zd.plants.from_urdf(write(tmp_path, "ball", text), frame="tool")


def test_a_path_leaving_the_workspace_is_reported_infeasible(tmp_path):
    arm = _ball_arm(tmp_path)
    shoulder = np.array([0.0, 0.0, 0.3])
    direction = np.array([0.6, 0.0, 0.8])
    times = np.linspace(0, 2, 21)
    radius = 0.5 + 0.2 * times  # leaves the shell |p - s| <= 0.7 after t = 1
    points = shoulder[:, None] + direction[:, None] * radius
    reach = arm.path_reach(times, points)
    outside = times > 1.0 + 1e-9
    np.testing.assert_allclose(reach.distance[~outside], 0, atol=1e-7)
    np.testing.assert_allclose(
        reach.distance[outside], radius[outside] - 0.7, rtol=0, atol=1e-7
    )
    assert reach.infeasible_intervals == [(1.1, 2.0)]
    with pytest.raises(zd.InfeasiblePathError, match="leaves the workspace") as info:
        arm.check_path(times, points)
    assert isinstance(info.value, ValueError)
    assert info.value.t == pytest.approx(1.1)
    np.testing.assert_allclose(info.value.point, points[:, 11])
    assert info.value.distance == pytest.approx(0.02, abs=1e-7)
    inside = shoulder[:, None] + direction[:, None] * (0.5 + 0.1 * times)
    assert arm.check_path(times, inside).feasible


def test_the_lqr_baseline_designs_on_pinocchios_linearization():
    arm = zd.plants.from_urdf(zd.plants.example_urdf("ur5"), frame="tool0")
    x0 = arm.state([0.2, -1.0, 1.2, -0.5, 1.1, 0.3])
    lqr = zd.lqr_tracker(arm, xeq=x0)
    A, B, C = arm.jacobians(x0)
    Q = np.zeros((15, 15))
    Q[:12, :12] = 1e3 * C.T @ C + 1e-2 * np.eye(12)
    Q[:12, :12] = (Q[:12, :12] + Q[:12, :12].T) / 2
    Q[12:, 12:] = 1e5 * np.eye(3)
    K, _, _ = ct.lqr(ct.ss(A, B, np.eye(12), 0), Q, np.eye(6), integral_action=C)
    np.testing.assert_allclose(lqr.design.K, K, rtol=1e-8, atol=1e-8)
    assert max(lqr.design.poles.real) < 0
    p0 = arm.output(x0)
    hold = zd.reference([f"{p:.17g} + 0*t" for p in p0], 0)
    loop = zd.closed_loop(arm, lqr, hold)
    X0 = np.concatenate([x0, np.zeros(3)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        resp = zd.simulate(loop, [0, 0.25, 0.5], X0=X0, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(_signals(loop, resp, "e"))) < 1e-8
