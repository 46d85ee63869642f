"""One design core: SISO is the one-output case of MIMO, numeric models go the same way.

Expected values are independent of the code under test: the single-output
formulas of eqs. (5), (14)-(16) written out here over zdcontrol's
``lie_derivative`` (each step expanded, as the paper's SISO derivation), the
two-link arm's M(q), C(q, dq), g(q) typed from Spong-Hutchinson-Vidyasagar
(Robot Modeling and Control, 2006, Sec. 7.4.2, uniform rods) and the closed
forms of the linear error equations.
"""

import math
import pickle
import warnings
from itertools import combinations

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.model.numeric import LambdifiedModel
from zdcontrol.symbolic.iosys import SymbolicIOSystem

M1 = M2 = 1.0
L1 = 1.0
LC1 = LC2 = 0.5
I1 = I2 = 1.0 / 12.0
G0 = 9.81


def mass(q2):
    m11 = M1 * LC1**2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * math.cos(q2)) + I1 + I2
    m12 = M2 * (LC2**2 + L1 * LC2 * math.cos(q2)) + I2
    return np.array([[m11, m12], [m12, M2 * LC2**2 + I2]])


def bias(q, dq):
    """C(q, dq) dq + g(q), angles from the horizontal."""
    h = -M2 * L1 * LC2 * math.sin(q[1])
    C = np.array([[h * dq[1], h * (dq[0] + dq[1])], [-h * dq[0], 0.0]])
    g = np.array(
        [
            (M1 * LC1 + M2 * L1) * G0 * math.cos(q[0])
            + M2 * LC2 * G0 * math.cos(q[0] + q[1]),
            M2 * LC2 * G0 * math.cos(q[0] + q[1]),
        ]
    )
    return C @ dq + g


@pytest.fixture(scope="module")
def arm():
    return zd.plants.two_link_arm()


#: The laws on the arm, with the parameters of the closed-form tests below.
ARM_LAWS = {
    "zd": lambda p: zd.zd_controller(p, [[2, 3], [4, 5]]),
    "izd": lambda p: zd.zd_controller(p, [[2, 3, 4], [3, 4, 5]], integral=True),
    "ftzd": lambda p: zd.zd_controller(p, 5, activation="sign-bi-power"),
    "zgd": lambda p: zd.zgd_controller(p, 5, eta=10.0, u0=0.2),
    "gd": lambda p: zd.gd_controller(p, 5, eta=10.0),
    "zg": lambda p: zd.zg_controller(p, [[2, 3], [4, 5]], eta=10.0, delta=0.5),
    "rzd": lambda p: zd.regularized_zd_controller(p, [[2, 3], [4, 5]], epsilon=1e-3),
    "izgd": lambda p: zd.integral_zgd_controller(p, 5, eta=10.0),
}


@pytest.fixture(scope="module")
def arm_blocks(arm):
    """The symbolic arm's controllers, built once (by law)."""
    cache: dict = {}

    def get(law):
        if law not in cache:
            cache[law] = ARM_LAWS[law](arm)
        return cache[law]

    return get


def _closed_form(lams, derivs, t):
    """Solution of prod(d/dt + lam_i) z = 0 with z^(k)(0) = derivs[k]."""
    lams = np.asarray(lams, dtype=float)
    V = np.vstack([(-lams) ** k for k in range(len(lams))])
    coef = np.linalg.solve(V, derivs)
    return np.exp(-np.outer(t, lams)) @ coef, np.exp(-np.outer(t, lams)) @ (
        -lams * coef
    )


def _out(loop, resp):
    return dict(zip(loop.output_labels, resp.outputs, strict=True))


# -- a 1 x 1 design is the single-output one, bit for bit --------------------------
def _siso_formulas(system, lams):
    """J and a of eqs. (5), (15) over lie_derivative, in the SISO order."""
    r = system.relative_degree().degree
    L = [
        sp.expand(zd.lie_derivative(system.h, system.f, system.states, k))
        for k in range(r + 1)
    ]
    c = [
        float(sum(math.prod(s) for s in combinations(lams, k))) for k in range(1, r + 1)
    ]
    yd = sp.symbols(f"yd0:{r + 1}", real=True)
    plant = L[r] + sum(ck * L[r - k] for k, ck in enumerate(c, start=1))
    ref = yd[r] + sum(ck * yd[r - k] for k, ck in enumerate(c, start=1))
    a = (sp.Matrix([L[r - 1]]).jacobian(system.states) * system.G)[0, 0]
    return plant - ref, a, c, yd


def _block(system, exprs, states=(), dynamics=()):
    yd = sp.symbols(f"yd0:{system.relative_degree().degree + 1}", real=True)
    return SymbolicIOSystem(
        states=list(states),
        inputs=[*system.states, *yd],
        dynamics=[system.numeric(e) for e in dynamics],
        outputs=[system.numeric(e) for e in exprs],
    )


@pytest.mark.parametrize(
    ("output", "lams"), [("x1 + x3", (1.0, 2.0, 3.0, 4.0)), ("nonlinear", (2.0, 3.0))]
)
def test_one_output_design_and_laws_equal_the_siso_formulas(output, lams):
    system = zd.plants.flexible_joint(output=output)
    J, a, c, yd = _siso_formulas(system, lams)
    design = zd.zd_design(system, lams)
    assert design == zd.mimo_design(system, lams)
    assert design.coefficients == tuple(c) and design.lambdas == lams
    assert design.J == J  # the same sympy tree, not only an equal value
    assert sp.simplify(design.decoupling - a) == 0
    assert design.reference_symbols == yd and design.error == system.h - yd[0]
    a = design.decoupling
    u = sp.Symbol("u_zgd", real=True)
    rng = np.random.default_rng(7)
    points = rng.uniform(-1, 1, (6, system.nstates + len(yd)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        zd_block = zd.zd_controller(system, lams)
    zgd = zd.zgd_controller(system, lams, eta=10.0)
    gd = zd.gd_controller(system, lams, eta=10.0, name="zgd")
    assert zd_block.design.law == -J / a
    assert zgd.design.dynamics[0] == -10.0 * a * (a * u + J)
    J0 = J.subs({s: 0 for s in yd[1:]})
    assert gd.design.dynamics[0] == -10.0 * a * (a * u + J0)
    hand = {
        "zd": (zd_block, _block(system, [-J / a])),
        "zgd": (zgd, _block(system, [u], [u], [-10.0 * a * (a * u + J)])),
        "gd": (gd, _block(system, [u], [u], [-10.0 * a * (a * u + J0)])),
    }
    for ours, theirs in hand.values():
        for p in points:
            x = [0.3] * ours.nstates
            np.testing.assert_array_equal(ours.output(0, x, p), theirs.output(0, x, p))
            if ours.nstates:
                np.testing.assert_array_equal(
                    ours.dynamics(0, x, p), theirs.dynamics(0, x, p)
                )


def test_relative_degree_is_the_one_output_view(fj_linear, arm):
    rd, vrd = fj_linear.relative_degree(), fj_linear.vector_relative_degree()
    assert isinstance(rd, zd.VectorRelativeDegree) and isinstance(rd, zd.RelativeDegree)
    assert rd.degrees == vrd.degrees == (4,) and int(rd) == rd.degree == 4
    assert rd.case == vrd.case == 1 and rd.statement == vrd.statement
    assert rd.decoupling == vrd.decoupling[0, 0] and rd.dbz_set is None
    assert rd.statement.startswith("L_G L_f^3 h = 26833.3")
    assert fj_linear.vector_relative_degree() is vrd  # one analysis per model
    assert arm.vector_relative_degree().statement.startswith("det A = ")
    with pytest.raises(zd.ModelError, match="use vector_relative_degree"):
        arm.relative_degree()


def test_the_record_squeezes_one_output_and_keeps_several(fj_linear, arm):
    one = zd.zd_design(fj_linear, 10)
    assert one.degree == 4 and one.order == 4 and one.degrees == (4,)
    assert one.lambdas == (10.0,) * 4 and one.reference_names[0] == "yd[0]"
    two = zd.zd_design(arm, [[1, 2, 3], 3], order=[3, 2])
    assert two.degree == (2, 2) and two.order == (3, 2)
    assert two.lambdas == ((1.0, 2.0, 3.0), (3.0, 3.0))
    assert two.coefficients == ((6.0, 11.0, 6.0), (6.0, 9.0))
    assert two.reference_names[1] == ("yd2[0]", "yd2[1]", "yd2[2]")
    assert two.J.shape == (2, 1) and two.error.shape == (2, 1)
    xi = sp.Symbol("xi", real=True)
    assert two.integral_terms([[xi], []]) == sp.Matrix([6.0 * xi, 0])
    with pytest.raises(zd.DesignError, match="one order per output"):
        zd.zd_design(arm, 3, order=3)


# -- the robust family for several outputs, on the two-link arm -------------------
def test_integral_zd_on_the_arm_each_error_follows_its_closed_form(arm, arm_blocks):
    lams = [[2.0, 3.0, 4.0], [3.0, 4.0, 5.0]]
    ctrl = arm_blocks("izd")
    assert ctrl.state_labels == ["xi1", "xi2"] and ctrl.output_labels == [
        "tau1",
        "tau2",
    ]
    loop = zd.closed_loop(arm, ctrl, zd.reference(["0.2*sin(t)", "0.1*cos(t)"], 2))
    T = np.linspace(0, 2, 21)
    x0 = {"q1": 0.3, "q2": -0.2, "dq1": 0.1}
    resp = zd.simulate(loop, T, X0=x0, rtol=1e-11, atol=1e-12)
    out = _out(loop, resp)
    # xi''' + c1 xi'' + c2 xi' + c3 xi = 0, xi(0) = 0, xi'(0) = e(0), xi'' = e'
    for key, lam, e0, de0 in (
        ("e1", lams[0], 0.3, 0.1 - 0.2),
        ("e2", lams[1], -0.3, 0.0),
    ):
        _, e = _closed_form(lam, [0.0, e0, de0], T)
        np.testing.assert_allclose(out[key], e, atol=1e-7)


def test_zg_on_the_arm_is_zd_where_the_decoupling_is_large(arm, arm_blocks):
    # det(A A^T) / delta^4 = 1 / (det M^2 delta^4) >= 1 (det M <= 0.4444), so
    # w = 1 everywhere: the ZD law exactly, and the closed form of ZD
    delta = 0.5
    grid = np.linspace(-3, 3, 61)
    assert min(1 / (np.linalg.det(mass(q)) ** 2 * delta**4) for q in grid) > 1
    lams = [[2.0, 3.0], [4.0, 5.0]]
    zg = arm_blocks("zg")
    assert zg.settings["delta"] == delta
    assert zg.state_labels == ["v[0]", "v[1]"]
    loop = zd.closed_loop(arm, zg, zd.reference(["0.2*sin(t)", "0.1 + 0*t"], 2))
    T = np.linspace(0, 2, 21)
    resp = zd.simulate(loop, T, rtol=1e-11, atol=1e-12)
    out = _out(loop, resp)
    e1, _ = _closed_form(lams[0], [0.0, -0.2], T)
    e2, _ = _closed_form(lams[1], [-0.1, 0.0], T)
    np.testing.assert_allclose(out["e1"], e1, atol=1e-7)
    np.testing.assert_allclose(out["e2"], e2, atol=1e-7)


def test_regularized_zd_on_the_arm_is_the_damped_least_squares_law(arm):
    eps = 1e-2
    rzd = zd.regularized_zd_controller(arm, [[2.0, 3.0], [4.0, 5.0]], epsilon=eps)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq, yd = (
            rng.uniform(-1, 1, 2),
            rng.uniform(-1, 1, 2),
            rng.uniform(-1, 1, (2, 3)),
        )
        A = np.linalg.inv(mass(q[1]))
        qdd0 = -A @ bias(q, dq)
        c1, c2 = np.array([5.0, 9.0]), np.array([6.0, 20.0])
        J = qdd0 + c1 * dq + c2 * q - (yd[:, 2] + c1 * yd[:, 1] + c2 * yd[:, 0])
        hand = -A.T @ np.linalg.solve(A @ A.T + eps * np.eye(2), J)
        got = rzd.output(0.0, [], np.concatenate([q, dq, yd[0], yd[1]]))
        np.testing.assert_allclose(got, hand, rtol=1e-10, atol=1e-12)


def test_regularized_zd_on_the_arm_tracks_like_zd_up_to_epsilon(arm, arm_blocks):
    lams = [[2.0, 3.0], [4.0, 5.0]]
    ref = zd.reference(["0.2*sin(t)", "0.1 + 0*t"], 2)
    T = np.linspace(0, 3, 31)
    e1, _ = _closed_form(lams[0], [0.0, -0.2], T)
    gaps = []
    for eps in (1e-4, 1e-3):
        rzd = (
            arm_blocks("rzd")
            if eps == 1e-3
            else zd.regularized_zd_controller(arm, lams, eps)
        )
        loop = zd.closed_loop(arm, rzd, ref)
        out = _out(loop, zd.simulate(loop, T, rtol=1e-11, atol=1e-12))
        gaps.append(np.max(np.abs(out["e1"] - e1)))
    # the residual of A u + J = 0 is eps (A A^T + eps I)^{-1} J: linear in eps
    assert 0 < gaps[0] < 1e-3 and 5 < gaps[1] / gaps[0] < 15


def test_integral_zgd_and_gd_on_the_arm_reject_a_constant_disturbance(arm):
    ctrl = zd.integral_zgd_controller(arm, [[2, 3, 4], [3, 4, 5]], eta=1e4)
    assert ctrl.state_labels == ["tau1", "tau2", "xi1", "xi2"]
    loop = zd.closed_loop(
        arm, ctrl, zd.reference(["0.2 + 0*t", "0.1 + 0*t"], 2), disturbance=True
    )
    assert loop.input_labels == ["d[0]", "d[1]"]
    resp = zd.simulate(
        loop,
        np.linspace(0, 12, 121),
        inputs={"d[0]": 0.5, "d[1]": -0.3},
        method="Radau",
    )
    out = _out(loop, resp)
    assert abs(out["e1"][-1]) < 1e-4 and abs(out["e2"][-1]) < 1e-4


# -- names: the controller's outputs are the plant's inputs -----------------------
def test_a_siso_controller_outputs_the_plant_input_name():
    x1, x2 = sp.symbols("x1 x2", real=True)
    plant = zd.AffineSystem([x1, x2], [x2, 0], [[0], [1]], x1, inputs=["w"])
    ctrl = zd.zd_controller(plant, [1, 2])
    ref = zd.reference(0, 2)
    assert ctrl.output_labels == ["w"]
    assert zd.zgd_controller(plant, [1, 2], eta=1.0).state_labels == ["w"]
    loop = ct.interconnect([plant.to_iosys(), ctrl, ref], inputs=[], outputs=["y"])
    t = np.linspace(0, 5, 51)
    resp = ct.input_output_response(
        loop, t, 0, [1.0, 0.0], solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12}
    )
    # closed by names: e'' + 3 e' + 2 e = 0, e(0) = 1, e'(0) = 0
    e = np.ravel(resp.outputs)
    np.testing.assert_allclose(e, 2 * np.exp(-t) - np.exp(-2 * t), atol=1e-7)
    built = zd.closed_loop(plant, ctrl, ref)
    assert built.output_labels == ["y", "yd", "e", "w", "x1", "x2"]
    lqr = zd.lqr_tracker(plant)
    pid = zd.pid_controller(plant, kp=1.0, ki=0.0, kd=1.0)
    assert lqr.output_labels == ["w"] and pid.output_labels == ["w"]
    with pytest.raises(zd.ModelError, match="no output w"):
        zd.closed_loop(plant, ct.ss([], [], [], 1, inputs="e", outputs="u"), ref)


# -- guards relative to the model's scale -------------------------------------------
def test_case_one_plants_of_any_scale_run_without_a_singularity():
    # a spacecraft axis: J = 2e7 kg m^2, a = 1/J = 5e-8
    axis = zd.AffineSystem(
        ["th", "om"], ["om", 0], [0, "1/J"], "th", params={"J": 2e7}, inputs=["M"]
    )
    # a 50 t crane's cart: F = m x'', a legitimate 5e6 N command at t = 0
    cart = zd.AffineSystem(
        ["p", "v"], ["v", 0], [0, "1/m"], "p", params={"m": 5e4}, inputs=["F"]
    )
    t = np.linspace(0, 4, 41)
    for plant, x0 in ((axis, {"th": 0.1}), (cart, {"p": 1.0})):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            ctrl = zd.zd_controller(plant, [10.0, 10.0])
        assert ctrl.settings["umax"] == math.inf
        loop = zd.closed_loop(plant, ctrl, zd.reference(0, 2))
        resp = zd.simulate(loop, t, X0=x0)
        e0 = next(iter(x0.values()))
        hand = e0 * (1 + 10 * t) * np.exp(-10 * t)  # (D + 10)^2 e = 0, e'(0) = 0
        np.testing.assert_allclose(resp.outputs[2], hand, atol=1e-6 * e0)
    assert abs(resp.outputs[3, 0]) > 1e6  # the crane's first command


@pytest.mark.parametrize("backend", ["control", "auto"])
def test_a_case_two_plant_trips_at_the_same_state_whatever_its_scale(backend):
    base = zd.plants.flexible_joint(output="nonlinear")
    stops = []
    for scale in (1e-9, 1.0, 1e9):
        plant = zd.AffineSystem(
            base.states, base.f, base.G * scale, base.h, base.params, name="y2"
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", zd.DBZWarning)
            ctrl = zd.zd_controller(plant, [5, 5])
        loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
        with pytest.raises(zd.SingularityError) as info:
            zd.simulate(
                loop,
                np.linspace(0, 10, 101),
                X0={"x1": 0.0, "x3": 0.55},
                backend=backend,
            )
        stops.append((info.value.t, np.asarray(info.value.x)))
    for t, x in stops[1:]:
        # the same stop; the rates there are ~1500 rad/s, so the state agrees
        # to the solver's tolerance times that
        assert t == pytest.approx(stops[0][0], rel=1e-6)
        np.testing.assert_allclose(x, stops[0][1], rtol=1e-4, atol=1e-8)


def test_the_singularity_message_says_what_happened(fj_linear, fj_nonlinear):
    ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    loop = zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, 10, umax=1.0), ref)
    with pytest.raises(zd.SingularityError) as info:
        zd.simulate(loop, np.linspace(0, 1, 11), X0={"x1": 0.5}, backend="control")
    text = str(info.value)
    assert "never vanishes" in text and "(Case I)" in text and "Case II" not in text
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        y2 = zd.zd_controller(fj_nonlinear, [5, 5])
    loop = zd.closed_loop(fj_nonlinear, y2, zd.reference("0.3 + 0.1*sin(t)", 2))
    with pytest.raises(zd.SingularityError) as info:
        zd.simulate(loop, [0, 1], X0={"x1": 0.3, "x3": 0.3}, backend="control")
    assert "vanishes on [Eq(x1, x3)]" in str(info.value)
    assert "zgd_controller" in str(info.value)


# -- limits of the tools that are still single-input single-output ----------------
def test_single_output_tools_name_their_limit(arm):
    ctrl = zd.zd_controller(arm, 5)
    with pytest.raises(zd.DesignError, match="C export of zd for several inputs: arm"):
        zd.sampled(ctrl, 1e-3)
    with pytest.raises(zd.DesignError, match="PID tuning for several outputs"):
        zd.pid_controller(arm)


# -- the numeric side of the model interface ---------------------------------------
@pytest.mark.parametrize("law", list(ARM_LAWS))
def test_a_numeric_arm_gives_the_symbolic_blocks_commands(arm, arm_blocks, law):
    theirs = arm_blocks(law)
    ours = ARM_LAWS[law](LambdifiedModel(arm))
    _same_commands(ours, theirs)


SISO_LAWS = {
    "zd": lambda p: zd.zd_controller(p, 5),
    "izd": lambda p: zd.zd_controller(p, 5, integral=True),
    "zgd": lambda p: zd.zgd_controller(p, 5, eta=10.0),
}


@pytest.mark.parametrize("law", list(SISO_LAWS))
def test_a_numeric_siso_model_gives_the_symbolic_blocks_commands(fj_linear, law):
    make = SISO_LAWS[law]
    _same_commands(make(LambdifiedModel(fj_linear)), make(fj_linear))


def _same_commands(ours, theirs):
    assert ours.input_labels == theirs.input_labels
    assert ours.output_labels == theirs.output_labels
    assert ours.state_labels == theirs.state_labels and ours.x0 == theirs.x0
    assert ours.settings == pytest.approx(theirs.settings, rel=1e-12)
    rng = np.random.default_rng(11)
    for _ in range(4):
        u = rng.uniform(-1, 1, theirs.ninputs)
        x = rng.uniform(-1, 1, theirs.nstates)
        np.testing.assert_allclose(
            ours.output(0.2, x, u), theirs.output(0.2, x, u), rtol=1e-11, atol=1e-9
        )
        if theirs.nstates:
            np.testing.assert_allclose(
                ours.dynamics(0.2, x, u),
                theirs.dynamics(0.2, x, u),
                rtol=1e-11,
                atol=1e-8,
            )


def test_a_numeric_loop_runs_like_the_symbolic_one(arm, arm_blocks):
    numeric = LambdifiedModel(arm)
    vrd = numeric.vector_relative_degree()
    assert vrd.degrees == (2, 2) and vrd.rank == 2 and vrd.case == 1
    assert "(stated by the model)" in vrd.statement
    ref = zd.reference(["0.2*sin(t)", "0.1*cos(t)"], 2)
    T = np.linspace(0, 2, 21)
    runs = []
    for model, ctrl in ((arm, arm_blocks("zd")), (numeric, ARM_LAWS["zd"](numeric))):
        loop = zd.closed_loop(model, ctrl, ref)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", zd.FallbackWarning)
            runs.append(zd.simulate(loop, T, X0={"q1": 0.3}, rtol=1e-10, atol=1e-12))
    assert runs[1].info.backend == "control"
    np.testing.assert_allclose(runs[1].outputs, runs[0].outputs, rtol=1e-7, atol=1e-9)
    K = [zd.lqr_tracker(m, xeq=[-np.pi / 2, 0, 0, 0]).K for m in (arm, numeric)]
    np.testing.assert_allclose(K[1], K[0], rtol=1e-10)
    copy = pickle.loads(pickle.dumps(ARM_LAWS["zgd"](numeric)))
    u = np.r_[0.3, 0.1, 0.0, 0.2, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0]
    np.testing.assert_allclose(
        copy.dynamics(0, [0.1, 0.2], u),
        arm_blocks("zgd").dynamics(0, [0.1, 0.2], u),
        rtol=1e-11,
    )


def test_a_numeric_model_refuses_laws_written_as_expressions(arm):
    numeric = LambdifiedModel(arm)
    design = zd.zd_design(numeric, 5)
    with pytest.raises(zd.DesignError, match="needs a symbolic model"):
        zd.controller_block(design, sp.Matrix([0, 0]))
    with pytest.raises(zd.DesignError, match="zero_dynamics for a numeric model"):
        zd.zero_dynamics(numeric)


def test_numeric_jacobians_are_the_symbolic_ones(arm, fj_linear):
    # the lambdified A, B, C against sympy's at the same point, input nonzero
    rng = np.random.default_rng(7)
    for plant in (arm, fj_linear):
        numeric = LambdifiedModel(plant)
        for _ in range(3):
            x = rng.uniform(-1, 1, plant.nstates)
            u = rng.uniform(-1, 1, plant.ninputs)
            for ours, theirs in zip(
                numeric.jacobians(x, u), plant.jacobians(x, u), strict=True
            ):
                np.testing.assert_allclose(
                    ours, np.array(theirs, dtype=float), rtol=1e-12, atol=1e-12
                )
    heavy = {"K_s": 2.0}
    ours = LambdifiedModel(fj_linear).jacobians(np.ones(4), [0.5], heavy)
    theirs = fj_linear.jacobians(np.ones(4), [0.5], heavy)
    np.testing.assert_allclose(ours[0], np.array(theirs[0], dtype=float))
    with pytest.raises(zd.ArgumentError, match="xeq needs 4 entries"):
        LambdifiedModel(fj_linear).jacobians(np.ones(3))
