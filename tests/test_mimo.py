"""MIMO models, decoupling matrices, ZD/ZGD on multi-joint arms, zero dynamics.

Expected values are typed independently here: the two-link M(q), C(q, dq),
g(q) of Spong-Hutchinson-Vidyasagar (Robot Modeling and Control, 2006,
Sec. 7.4.2, uniform rods), the computed-torque law, Spong's flexible-joint
decoupling matrix M(q)^{-1} K J^{-1}, closed-form error responses and the
hand-derived zero dynamics of the Pendubot and of the paper's plant.
"""

import math
import warnings

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd

G0 = 9.81
M1 = M2 = 1.0
L1 = 1.0
LC1 = LC2 = 0.5
I1 = I2 = 1.0 / 12.0


def mass(q2):
    m11 = M1 * LC1**2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * math.cos(q2)) + I1 + I2
    m12 = M2 * (LC2**2 + L1 * LC2 * math.cos(q2)) + I2
    return np.array([[m11, m12], [m12, M2 * LC2**2 + I2]])


def coriolis(q2, dq1, dq2):
    h = -M2 * L1 * LC2 * math.sin(q2)
    return np.array([[h * dq2, h * (dq1 + dq2)], [-h * dq1, 0.0]])


def gravity(q1, q2):
    return np.array(
        [
            (M1 * LC1 + M2 * L1) * G0 * math.cos(q1)
            + M2 * LC2 * G0 * math.cos(q1 + q2),
            M2 * LC2 * G0 * math.cos(q1 + q2),
        ]
    )


@pytest.fixture(scope="module")
def arm():
    return zd.plants.two_link_arm()


@pytest.fixture(scope="module")
def flexarm():
    return zd.plants.flexible_joint_arm()


def _numeric(system, expr, x):
    point = dict(zip(system.states, x, strict=True))
    return np.array(system.numeric(expr).xreplace(point).evalf(), dtype=float)


def test_two_link_arm_degrees_and_decoupling(arm):
    vrd = arm.vector_relative_degree()
    assert vrd.degrees == (2, 2)
    assert vrd.rank == 2
    assert vrd.case == 1 and vrd.singular_set is None
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = rng.uniform(-2, 2, 4)
        A = _numeric(arm, vrd.decoupling, x)
        np.testing.assert_allclose(A, np.linalg.inv(mass(x[1])), rtol=1e-12)


def test_zd_law_is_computed_torque(arm):
    lams = [[3.0, 4.0], [5.0, 6.0]]
    ctrl = zd.zd_controller(arm, lams)
    assert ctrl.output_labels == ["tau1", "tau2"]
    assert ctrl.input_labels == [
        *("q1", "q2", "dq1", "dq2"),
        *("yd1[0]", "yd1[1]", "yd1[2]", "yd2[0]", "yd2[1]", "yd2[2]"),
    ]
    Kd = np.diag([3.0 + 4.0, 5.0 + 6.0])
    Kp = np.diag([3.0 * 4.0, 5.0 * 6.0])
    rng = np.random.default_rng(2)
    for _ in range(5):
        q, dq = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        yd = rng.uniform(-1, 1, (2, 3))  # per joint: qd, dqd, ddqd
        u_in = np.concatenate([q, dq, yd[0], yd[1]])
        tau = np.asarray(ctrl.output(0.0, [], u_in), dtype=float)
        e, de = q - yd[:, 0], dq - yd[:, 1]
        expected = (
            mass(q[1]) @ (yd[:, 2] - Kd @ de - Kp @ e)
            + coriolis(q[1], *dq) @ dq
            + gravity(*q)
        )
        np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-10)


def test_flexible_joint_arm_decoupling(flexarm):
    vrd = flexarm.vector_relative_degree()
    assert flexarm.nstates == 8 and flexarm.ninputs == 2
    assert vrd.degrees == (4, 4) and vrd.case == 1
    K, Jm = np.diag([100.0, 100.0]), np.diag([0.5, 0.5])
    rng = np.random.default_rng(3)
    for _ in range(3):
        x = rng.uniform(-2, 2, 8)
        A = _numeric(flexarm, vrd.decoupling, x)
        expected = np.linalg.inv(mass(x[1])) @ K @ np.linalg.inv(Jm)
        np.testing.assert_allclose(A, expected, rtol=1e-12)


def _closed_form(lams, derivs, t):
    """Solution of prod(d/dt + lam) e = 0 with e^(k)(0) = derivs[k]."""
    lams = np.asarray(lams, dtype=float)
    V = np.vstack([(-lams) ** k for k in range(len(lams))])
    coef = np.linalg.solve(V, derivs)
    return np.exp(-np.outer(t, lams)) @ coef


def test_flexible_arm_tracks_two_sinusoids_on_closed_form(flexarm):
    lams = [[2.0, 3.0, 4.0, 5.0], [3.0, 4.0, 5.0, 6.0]]
    ctrl = zd.zd_controller(flexarm, lams)
    ref = zd.reference(["0.5*sin(t)", "0.3*sin(2*t)"], 4)
    loop = zd.closed_loop(flexarm, ctrl, ref)
    # rest equilibrium at q = 0: th = q + K^{-1} g(q), so e^(k)(0) = -yd^(k)(0)
    g = gravity(0.0, 0.0)
    x0 = {"th1": g[0] / 100.0, "th2": g[1] / 100.0}
    T = np.linspace(0, 2.5, 51)
    for backend in ("auto", "control"):
        resp = zd.simulate(loop, T, X0=x0, backend=backend, rtol=1e-11, atol=1e-12)
        out = dict(zip(loop.output_labels, resp.outputs, strict=True))
        e1 = _closed_form(lams[0], [0.0, -0.5, 0.0, 0.5], T)
        e2 = _closed_form(lams[1], [0.0, -0.6, 0.0, 0.3 * 8], T)
        assert np.max(np.abs(out["e1"] - e1)) <= 1e-6
        assert np.max(np.abs(out["e2"] - e2)) <= 1e-6
        np.testing.assert_allclose(out["yd1"], 0.5 * np.sin(T), atol=1e-12)


def test_two_link_arm_zd_and_zgd_backends_agree(arm):
    ref = zd.reference(["0.5*sin(t)", "0.3*cos(2*t)"], 2)
    T = np.linspace(0, 2, 21)
    for ctrl in (
        zd.zd_controller(arm, 5),
        zd.zgd_controller(arm, [[5, 5], [5, 5]], eta=1e3),
    ):
        loop = zd.closed_loop(arm, ctrl, ref)
        a = zd.simulate(loop, T, backend="auto", method="Radau")
        b = zd.simulate(loop, T, backend="control", method="Radau")
        assert a.info.backend != "control"
        np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-6, atol=1e-7)
        e = a.outputs[loop.output_labels.index("e2")]
        assert abs(e[0] + 0.3) < 1e-12 and abs(e[-1]) < 0.05


def test_zd_error_per_output_closed_form_two_link(arm):
    ctrl = zd.zd_controller(arm, [[2.0, 3.0], [4.0, 5.0]])
    loop = zd.closed_loop(arm, ctrl, zd.reference(["0.2*sin(t)", "0.1 + 0*t"], 2))
    T = np.linspace(0, 3, 31)
    resp = zd.simulate(loop, T, rtol=1e-11, atol=1e-12)
    out = dict(zip(loop.output_labels, resp.outputs, strict=True))
    np.testing.assert_allclose(
        out["e1"], _closed_form([2, 3], [0.0, -0.2], T), atol=1e-7
    )
    np.testing.assert_allclose(
        out["e2"], _closed_form([4, 5], [-0.1, 0.0], T), atol=1e-7
    )
    m = zd.per_output_metrics(resp, ["tau1", "tau2"])
    assert m["e2"].max_error == pytest.approx(0.1, rel=1e-9)
    assert m["e1"].max_error == pytest.approx(np.max(np.abs(out["e1"])), rel=1e-12)


def test_minimum_norm_law():
    # one output, two inputs: A = [1, 2], u = -A^T J / |A|^2
    sys = zd.AffineSystem(["x"], ["-x"], [[1, 2]], "x", inputs=["a", "b"])
    ctrl = zd.zd_controller(sys, [4.0])
    x, yd0, yd1 = 0.7, 0.2, -0.3
    J = -x + 4.0 * x - (yd1 + 4.0 * yd0)
    u = np.asarray(ctrl.output(0.0, [], [x, yd0, yd1]), dtype=float)
    np.testing.assert_allclose(u, -np.array([1.0, 2.0]) * J / 5.0, rtol=1e-12)


def _singular_plant():
    # A = diag(x1, 1): det A = x1 vanishes on x1 = 0
    return zd.AffineSystem(["x1", "x2"], [0, 0], [["x1", 0], [0, 1]], ["x1", "x2"])


def test_singular_decoupling_case_ii_and_singularity_error():
    sys = _singular_plant()
    vrd = sys.vector_relative_degree()
    assert vrd.case == 2
    assert vrd.singular_set == [sp.Eq(sp.Symbol("x1", real=True), 0)]
    with pytest.warns(zd.DBZWarning, match="MIMO DBZ"):
        ctrl = zd.zd_controller(sys, 2.0)
    loop = zd.closed_loop(sys, ctrl, zd.reference(["1 - t", "0*t"], 1))
    with pytest.raises(zd.SingularityError) as info:
        zd.simulate(loop, np.linspace(0, 2, 21), X0={"x1": 1.0})
    err = info.value
    assert 0.0 < err.t < 1.2 and abs(err.x[0]) < 0.1
    assert "det A" in str(err)


def test_pendubot_zero_dynamics_unstable_and_warned():
    plant = zd.plants.pendubot()
    z = plant.zero_dynamics()
    rate = math.sqrt(M2 * LC2 * G0 / (M2 * LC2**2 + I2))  # hand derivation
    assert z.dimension == 2 and z.minimum_phase is False
    np.testing.assert_allclose(np.sort(z.eigenvalues.real), [-rate, rate], rtol=1e-9)
    np.testing.assert_allclose(
        np.sort_complex(z.invariant_zeros),
        np.sort_complex(z.normal_form_eigenvalues),
        atol=1e-9,
    )
    with pytest.warns(zd.ZeroDynamicsWarning, match="unstable"):
        zd.zd_controller(plant, 5.0)


def test_flexible_joint_hub_output_zero_dynamics_two_methods():
    z = zd.plants.flexible_joint(output="x1").zero_dynamics()
    p = zd.plants.TABLE1
    w = math.sqrt((p["K_s"] - p["m"] * p["g"] * p["h"]) / p["J_l"])
    np.testing.assert_allclose(np.sort(z.eigenvalues.imag), [-w, w], rtol=1e-9)
    np.testing.assert_allclose(
        np.sort_complex(z.invariant_zeros),
        np.sort_complex(z.normal_form_eigenvalues),
        atol=1e-8,
    )
    assert z.minimum_phase is None  # a centre: undecided by the linearization
    assert z.normal_form["eta_dot"][-1].has(sp.sin)


def test_zero_dynamics_dimensions():
    assert zd.plants.flexible_joint().zero_dynamics().dimension == 0
    assert zd.plants.two_link_arm().zero_dynamics().minimum_phase is True
    y2 = zd.plants.flexible_joint(output="nonlinear").zero_dynamics()
    assert y2.dimension == 2 and y2.eigenvalues is None and y2.minimum_phase is None


def test_siso_unchanged_by_outputs_keyword():
    a = zd.AffineSystem(["x"], ["-x"], [1], "x", output="z")
    b = zd.AffineSystem(["x"], ["-x"], [1], "x", outputs=["z"])
    assert a == b and a.output_name == "z" and a.noutputs == 1
    two = zd.AffineSystem(["x1", "x2"], [0, 0], [[1, 0], [0, 1]], ["x1", "x2"])
    assert two.output_names == ("y1", "y2")
    assert two.to_iosys().output_labels == ["y1", "y2", "x1", "x2"]


def test_gd_mimo_ignores_path_derivatives(arm):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gd = zd.gd_controller(arm, 5, eta=10.0)
    assert gd.state_labels == ["tau1", "tau2"] and gd.kind == "gd"
    # the GD dynamics read yd<i>[0] only
    free = {str(s) for e in gd.sym_dynamics for s in e.free_symbols}
    assert "yd1_1" not in free and "yd1_2" not in free and "yd1_0" in free


def test_decentralized_pid_baseline_backends_agree(arm):
    pid = zd.decentralized_pid(arm, 400, 200, 40)
    loop = zd.closed_loop(arm, pid, zd.reference(["0.5*sin(t)", "0.3*cos(2*t)"], 2))
    T = np.linspace(0, 5, 51)
    a = zd.simulate(loop, T, backend="auto")
    b = zd.simulate(loop, T, backend="control")
    assert a.info.backend != "control"  # the fused backend composes the MIMO loop
    # (the filtered derivative kick at t = 0 is stiff: solver-level agreement)
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-5, atol=1e-5)
    e = dict(zip(loop.output_labels, a.outputs, strict=True))
    # PID lags a moving path; ZD does not (see the closed-form tests above)
    assert 1e-3 < np.max(np.abs(e["e1"][20:])) < 0.05


def test_decentralized_pid_sign_and_gains(arm):
    pid = zd.decentralized_pid(arm, [3.0, 5.0], 0.0, 0.0)
    np.testing.assert_allclose(np.asarray(pid.D), -np.diag([3.0, 5.0]))


def _double_integrators():
    return zd.AffineSystem(
        ["a", "b", "c", "d"],
        ["b", 0, "d", 0],
        [[0, 0], [1, 0], [0, 0], [0, 1]],
        ["a", "c"],
    )


def test_lqr_tracker_exact_on_a_linear_plant():
    plant = _double_integrators()
    lqr = zd.mimo_lqr_tracker(plant)
    A = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]], float)
    B = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
    K, _, _ = ct.lqr(A, B, 100 * np.eye(4), np.eye(2))
    np.testing.assert_allclose(lqr.K, K, rtol=1e-10)
    loop = zd.closed_loop(plant, lqr, zd.reference(["sin(t)", "cos(t)"], 2))
    T = np.linspace(0, 5, 51)
    resp = zd.simulate(loop, T, X0={"b": 1.0, "c": 1.0}, rtol=1e-11, atol=1e-12)
    out = dict(zip(loop.output_labels, resp.outputs, strict=True))
    assert np.max(np.abs(out["e1"])) < 1e-6 and np.max(np.abs(out["e2"])) < 1e-6


def test_lqr_tracker_on_the_arm_lags_zd(arm):
    lqr = zd.mimo_lqr_tracker(arm, xeq=[-np.pi / 2, 0, 0, 0])
    ref = zd.reference(["-pi/2 + 0.2*sin(t)", "0.2*sin(2*t)"], 2)
    loop = zd.closed_loop(arm, lqr, ref)
    resp = zd.simulate(loop, np.linspace(0, 5, 51), X0={"q1": -np.pi / 2})
    out = dict(zip(loop.output_labels, resp.outputs, strict=True))
    assert 1e-3 < np.max(np.abs(out["e1"])) < 0.2


def test_paper_y2_puzzle_zero_dynamics_carry_the_state_to_the_dbz_line():
    plant = zd.plants.flexible_joint(output="nonlinear")
    p = zd.plants.TABLE1
    # the equilibrium on the circle y2 = 0.3: K_s x3 = m g h sin(x1 + x3)
    from scipy.optimize import fsolve

    x1, x3 = fsolve(
        lambda v: [
            v[0] ** 2 + v[1] ** 2 - 0.3,
            p["K_s"] * v[1] - p["m"] * p["g"] * p["h"] * np.sin(v[0] + v[1]),
        ],
        [0.55, 0.0],
    )
    z = plant.zero_dynamics(at=[x1, 0, x3, 0])
    np.testing.assert_allclose(
        np.sort_complex(z.invariant_zeros),
        np.sort_complex(z.normal_form_eigenvalues),
        atol=1e-8,
    )
    w = float(np.max(z.eigenvalues.imag))
    assert z.minimum_phase is None and np.max(np.abs(z.eigenvalues.real)) < 1e-9
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zgd_controller(plant, [5, 5], eta=1e3)
    loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    T = np.linspace(0, 3.2, 3201)
    resp = zd.simulate(
        loop,
        T,
        X0={"x1": 0.41, "x3": 0.4},
        method="Radau",
        on_failure="return",
        divergence_bound=1e3,
    )
    out = dict(zip(loop.output_labels, resp.outputs, strict=True))
    t = resp.time
    assert resp.outcome.status == "diverged" and 2.8 < resp.outcome.t_stop < 3.0
    x = resp.outcome.error.x
    assert abs(x[0] - x[2]) < 0.02  # back on the DBZ line x1 = x3
    assert np.max(np.abs(out["e"][(t > 1.5) & (t < 2.5)])) < 1e-4  # y2 tracked
    phi = np.arctan2(out["x3"], out["x1"])
    peaks = t[1:-1][(phi[1:-1] > phi[:-2]) & (phi[1:-1] > phi[2:])]
    # the angle on the circle swings with the zero dynamics' frequency
    np.testing.assert_allclose(np.diff(peaks), 2 * np.pi / w, rtol=0.03)


def test_minimum_norm_loop_error_closed_form():
    sys = zd.AffineSystem(["x"], ["-x"], [[1, 2]], "x", inputs=["a", "b"])
    loop = zd.closed_loop(sys, zd.zd_controller(sys, [4.0]), zd.reference("sin(t)", 1))
    assert loop.output_labels == ["y", "yd", "e", "a", "b", "x"]
    T = np.linspace(0, 2, 41)
    resp = zd.simulate(loop, T, X0={"x": 0.5}, rtol=1e-11, atol=1e-12)
    out = dict(zip(loop.output_labels, resp.outputs, strict=True))
    np.testing.assert_allclose(out["e"], 0.5 * np.exp(-4 * T), atol=1e-8)
    np.testing.assert_allclose(out["b"], 2 * out["a"], rtol=1e-9, atol=1e-12)


def test_from_dynamics_with_outputs_and_copies_keep_them():
    sys = zd.AffineSystem.from_dynamics(
        ["x1", "x2"],
        ["x2 + u1", "-x1 + k*u2"],
        ["u1", "u2"],
        ["x1", "x2"],
        params={"k": 2.0},
        outputs=["p", "v"],
    )
    assert sys.output_names == ("p", "v") and sys.vector_relative_degree().degrees == (
        1,
        1,
    )
    assert sys.with_params(k=3.0).output_names == ("p", "v")
    other = sys.with_output(["x1 + x2", "x2"], outputs=["s", "v"])
    assert other.output_names == ("s", "v")
    assert sys.with_output("x1").noutputs == 1
    A = sys.vector_relative_degree().decoupling
    assert A == sp.Matrix([[1, 0], [0, sp.Symbol("k", real=True)]])
