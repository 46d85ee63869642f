"""Reference generators, ZD/ZGD/GD blocks, closed loops and simulate, by hand."""

import math
import warnings

import control as ct
import numpy as np
import pytest
import sympy as sp
from conftest import eq23_bracket

import zdcontrol as zd
from zdcontrol import DesignError, ModelError, ReferenceSignalError, SingularityError
from zdcontrol.symbolic.iosys import TIME

REF1 = "pi*sin(t)/4 + pi/4"
X0 = {"x1": 0.2, "x2": -0.1, "x3": 0.05, "x4": 0.3}


def _hand_errors(x, p):
    """e, e', e'', e''' at t = 0 for y1 and REF1, from hand-typed Lie derivatives."""
    x1, x2, x3, x4 = x
    mgh = p["m"] * p["g"] * p["h"]
    lie = [
        x1 + x3,
        x2 + x4,
        -p["K_s"] / p["J_l"] * x3 + mgh / p["J_l"] * math.sin(x1 + x3),
        -p["K_s"] / p["J_l"] * x4 + mgh / p["J_l"] * (x2 + x4) * math.cos(x1 + x3),
    ]
    # REF1 = pi/4 sin t + pi/4 and its derivatives, at t = 0
    yd = [math.pi / 4, math.pi / 4, 0.0, -math.pi / 4]
    return np.array(lie) - np.array(yd)


def _closed_form_distinct(lams, e0, t):
    lams = np.asarray(lams, dtype=float)
    V = np.vander(-lams, len(lams), increasing=True).T  # V[k, i] = (-lam_i)^k
    C = np.linalg.solve(V, e0)
    return (C[None, :] * np.exp(-np.outer(t, lams))).sum(axis=1)


def _closed_form_repeated(lam, e0, t):
    """e = (C0 + C1 t + C2 t^2 + C3 t^3) exp(-lam t), fitted to e^{(k)}(0)."""
    n = len(e0)
    M = np.zeros((n, n))
    for k in range(n):  # e^{(k)}(0) = sum_j binom(k, j) j! C_j (-lam)^{k-j}
        for j in range(k + 1):
            M[k, j] = math.comb(k, j) * math.factorial(j) * (-lam) ** (k - j)
    C = np.linalg.solve(M, e0)
    return np.polyval(C[::-1], t) * np.exp(-lam * t)


@pytest.fixture(scope="module")
def ref4():
    return zd.reference(REF1, 4)


# -- Theorem 2 ----------------------------------------------------------------
@pytest.mark.parametrize("lams", [(2, 3, 5, 7), (5, 5, 5, 5)])
def test_theorem2_error_follows_closed_form(fj_linear, table1, ref4, lams):
    loop = zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, lams), ref4)
    T = np.linspace(0, 10, 1001)
    resp = zd.simulate(loop, T, X0=X0, rtol=1e-11, atol=1e-12)
    e0 = _hand_errors([X0[k] for k in ("x1", "x2", "x3", "x4")], table1)
    if len(set(lams)) == 4:
        expected = _closed_form_distinct(lams, e0, T)
    else:
        expected = _closed_form_repeated(lams[0], e0, T)
    e = resp.outputs[list(resp.output_labels).index("e")]
    assert abs(e[0] - e0[0]) < 1e-12
    assert np.max(np.abs(e - expected)) <= 1e-6


def test_zd_residual_below_1e_8(fj_linear, ref4):
    loop = zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, 10), ref4)
    T = np.linspace(0, 20, 2001)
    resp = zd.simulate(loop, T, rtol=1e-10, atol=1e-12)
    e = resp.outputs[2]
    assert np.max(np.abs(e[T >= 10])) <= 1e-8


def test_zd_law_is_eq14(fj_linear):
    ctrl = zd.zd_controller(fj_linear, [1, 2, 3, 4])
    d = ctrl.design
    yd = d.reference_symbols
    # hand: u = -(L4 + 10 L3 + 35 L2 + 50 L1 + 24 L0 - (yd4 + 10 yd3 + ...)) / a
    L = [fj_linear.lie_f(k) for k in range(5)]
    J = L[4] + 10 * L[3] + 35 * L[2] + 50 * L[1] + 24 * L[0]
    J -= yd[4] + 10 * yd[3] + 35 * yd[2] + 50 * yd[1] + 24 * yd[0]
    assert sp.simplify(d.law + J / d.decoupling) == 0
    assert d.kind == "zd" and d.states == () and d.dynamics == ()
    assert ctrl.input_labels == ["x1", "x2", "x3", "x4"] + [
        f"yd[{k}]" for k in range(5)
    ]
    assert ctrl.output_labels == ["u"]
    assert ctrl.nstates == 0
    assert "frac" in ctrl._repr_latex_()


# -- disturbance, noise, mismatch ------------------------------------------------
def test_constant_disturbance_gives_hand_computed_offset(fj_linear, ref4, table1):
    """With u + d at the plant the error ODE gains a * d, so e_ss = a d / c_4."""
    lam, d = 10.0, 1e-3
    loop = zd.closed_loop(
        fj_linear, zd.zd_controller(fj_linear, lam), ref4, disturbance=True
    )
    assert loop.input_labels == ["d"]
    T = np.linspace(0, 8, 801)
    resp = zd.simulate(loop, T, inputs={"d": d})
    p = table1
    a = p["K_s"] * p["K_m"] * p["K_g"] / (p["R_m"] * p["J_h"] * p["J_l"])
    np.testing.assert_allclose(resp.outputs[2][T >= 5], a * d / lam**4, rtol=1e-5)
    # the loop output u is the controller's command, not u + d
    nominal = zd.simulate(
        zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, lam), ref4), T
    )
    assert not np.allclose(resp.outputs[3], nominal.outputs[3])


def test_zero_noise_equals_no_noise(fj_linear, ref4):
    ctrl = zd.zd_controller(fj_linear, 10)
    noisy = zd.closed_loop(fj_linear, ctrl, ref4, noise=True)
    assert noisy.input_labels == ["n[0]", "n[1]", "n[2]", "n[3]"]
    T = np.linspace(0, 2, 201)
    a = zd.simulate(noisy, T)
    b = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref4), T)
    np.testing.assert_allclose(a.outputs, b.outputs, atol=1e-8)
    # a bias on the measured x1 reaches the loop: the error no longer vanishes
    c = zd.simulate(noisy, np.linspace(0, 8, 801), inputs={"n[0]": 0.01})
    assert np.max(np.abs(c.outputs[2][-100:])) > 1e-3


def test_model_mismatch_params_equal_second_model(fj_linear, ref4):
    ctrl = zd.zd_controller(fj_linear, 10)
    T = np.linspace(0, 4, 401)
    mismatch = {"J_l": 0.0059 * 1.2, "K_s": 1.61 * 0.8}
    a = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref4, params=mismatch), T)
    other = zd.plants.flexible_joint(params=mismatch)
    b = zd.simulate(zd.closed_loop(other, ctrl, ref4), T)
    np.testing.assert_allclose(a.outputs, b.outputs, atol=1e-9)
    c = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref4), T, params=mismatch)
    np.testing.assert_allclose(a.outputs, c.outputs, atol=1e-9)
    nominal = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref4), T)
    assert np.max(np.abs(a.outputs[2] - nominal.outputs[2])) > 1e-4


def test_hand_wired_interconnect_equals_closed_loop(fj_linear, ref4):
    ctrl = zd.zd_controller(fj_linear, 10)
    plant = fj_linear.to_iosys()
    summer = ct.summing_junction(inputs=["y", "-yd"], output="e", name="err")
    hand = ct.interconnect(
        [plant, ref4, ctrl, summer],
        connections=[
            *[[f"zd.x{i}", f"plant.x{i}"] for i in range(1, 5)],
            *[[f"zd.yd[{k}]", f"ref.yd[{k}]"] for k in range(5)],
            ["plant.u", "zd.u"],
            ["err.y", "plant.y"],
            ["err.yd", "ref.yd[0]"],
        ],
        outlist=["err.e", "plant.y"],
        outputs=["e", "y"],
    )
    T = np.linspace(0, 3, 301)
    a = zd.simulate(hand, T, X0=X0)
    b = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref4), T, X0=X0)
    np.testing.assert_allclose(a.outputs[0], b.outputs[2], atol=1e-9)


# -- Case II: ZD singular, ZGD bounded ------------------------------------------
@pytest.fixture(scope="module")
def zd_y2(fj_nonlinear):
    with pytest.warns(zd.DBZWarning, match="vanishes on"):
        return zd.zd_controller(fj_nonlinear, [5, 5])


def test_zd_on_dbz_set_raises(fj_nonlinear, zd_y2):
    loop = zd.closed_loop(fj_nonlinear, zd_y2, zd.reference("0.3 + 0.1*sin(t)", 2))
    with pytest.raises(SingularityError) as info:
        zd.simulate(loop, np.linspace(0, 5, 51), X0={"x1": 0.3, "x3": 0.3})
    assert info.value.t == 0.0
    np.testing.assert_allclose(info.value.x, [0.3, 0.0, 0.3, 0.0])
    assert isinstance(info.value, ArithmeticError)


@pytest.mark.parametrize("backend", ["control", "auto"])
@pytest.mark.parametrize("x0", [(0.0, 0.55), (0.31, 0.30)])
def test_zd_near_dbz_set_reports_the_time(fj_nonlinear, zd_y2, x0, backend):
    loop = zd.closed_loop(fj_nonlinear, zd_y2, zd.reference("0.3 + 0.1*sin(t)", 2))
    with pytest.raises(SingularityError, match=r"at t = \d") as info:
        zd.simulate(
            loop,
            np.linspace(0, 10, 101),
            X0={"x1": x0[0], "x3": x0[1]},
            backend=backend,
        )
    assert 0 < info.value.t < 10
    x = info.value.x
    # where it stopped, x1 - x3 is small and the demanded input explodes
    assert abs(x[0] - x[2]) < 0.1
    assert abs(x[1]) > 10


@pytest.fixture(scope="module")
def zgd_runs(fj_nonlinear):
    ref = zd.reference("0.3 + 0.1*sin(t)", 2)
    T = np.linspace(0, 12, 1201)
    runs = {}
    for eta in (1e2, 1e3, 1e4):
        loop = zd.closed_loop(
            fj_nonlinear, zd.zgd_controller(fj_nonlinear, [5, 5], eta), ref
        )
        runs[eta] = zd.simulate(loop, T, X0={"x1": 0.5}, rtol=1e-8, atol=1e-10)
    return T, runs


def test_zgd_error_scales_like_one_over_eta(zgd_runs):
    T, runs = zgd_runs
    window = T >= 8
    err = {eta: np.max(np.abs(r.outputs[2][window])) for eta, r in runs.items()}
    for lo, hi in ((1e2, 1e3), (1e3, 1e4)):
        assert 5 < err[lo] / err[hi] < 20


def test_zgd_error_within_theorem3_bound(zgd_runs, table1):
    T, runs = zgd_runs
    p = table1
    window = T >= 8
    for eta, r in runs.items():
        out = dict(zip(r.output_labels, r.outputs, strict=True))
        gap = (out["x1"] - out["x3"])[window]
        alpha, beta = np.min(gap**2), np.max(np.abs(gap))
        gamma = np.max(np.abs(np.gradient(out["u"], T)[window]))
        bound = (
            p["R_m"]
            * p["J_h"]
            * gamma
            * beta
            / (2 * eta * p["K_m"] * p["K_g"] * alpha * 25)
        )
        assert np.max(np.abs(out["e"][window])) <= bound


def test_zgd_initial_control_default(fj_nonlinear):
    ctrl = zd.zgd_controller(fj_nonlinear, [5, 5], 10.0, u0=0.7)
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3", 2))
    assert zd.initial_state(loop)[-1] == 0.7
    assert zd.initial_state(loop, {"u": -1.0})[-1] == -1.0


def test_gd_uses_no_reference_derivatives(fj_linear):
    ctrl = zd.gd_controller(fj_linear, 10, eta=1e-6)
    yd = ctrl.design.reference_symbols
    dudt = ctrl.design.dynamics[0]
    assert dudt.has(yd[0])
    assert not any(dudt.has(s) for s in yd[1:])


# -- reference generators ----------------------------------------------------------
def test_reference_derivatives_exact():
    ref = zd.reference("sin(2*t)", 3)
    t = 0.7
    got = ref.output(t, [], [])
    expected = [
        math.sin(1.4),
        2 * math.cos(1.4),
        -4 * math.sin(1.4),
        -8 * math.cos(1.4),
    ]
    np.testing.assert_allclose(got, expected, rtol=1e-14)


def test_smooth_step_is_prefilter_step_response():
    step = zd.smooth_step(2.0, order=2, rate=3.0)
    # unit-step response of (a/(s+a))^3 by hand: 1 - e^{-at}(1 + at + (at)^2/2)
    t = np.linspace(0, 4, 9)
    sys = ct.tf([27.0], [1, 9, 27, 27])
    ct_resp = ct.step_response(sys, t)
    ours = np.array([step.output(ti, [], [])[0] for ti in t])
    np.testing.assert_allclose(ours, 2 * ct_resp.outputs, atol=1e-9)
    np.testing.assert_allclose(step.output(0.0, [], []), 0.0, atol=1e-15)


@pytest.mark.parametrize(
    ("expr", "match"),
    [
        ("Abs(t - 1)", "Abs"),
        ("Heaviside(t - 1)", "Heaviside"),
        ("sign(t)*t**2", "sign"),
        (sp.Piecewise((0, TIME < 1), (TIME - 1, True)), "Piecewise"),
        ("sin(t)*k", "free symbols"),
        ("1/t", "not finite at t = 0"),
    ],
)
def test_bad_references(expr, match):
    with pytest.raises(ReferenceSignalError, match=match):
        zd.reference(expr, 2)


@pytest.mark.parametrize(
    ("expr", "match"),
    [
        ("Piecewise((0, t < 1), (t - 1, True))", "Piecewise is not a function"),
        ("sin(", "cannot parse"),
    ],
)
def test_unparsable_references(expr, match):
    with pytest.raises(zd.ExpressionError, match=match):
        zd.reference(expr, 2)


# -- error cases ------------------------------------------------------------------
def test_design_errors(fj_linear, fj_nonlinear):
    with pytest.raises(DesignError, match="got 2 lambda"):
        zd.zd_controller(fj_linear, [1, 2])
    with pytest.raises(DesignError, match="> 0"):
        zd.zd_controller(fj_linear, [1, 2, 3, -4])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        with pytest.raises(DesignError, match="> 0"):
            zd.zd_controller(fj_nonlinear, [0, 1])
    for eta in (0, -1.0, float("inf")):
        with pytest.raises(DesignError, match="eta must be finite and > 0"):
            zd.zgd_controller(fj_nonlinear, [5, 5], eta)
    with pytest.raises(DesignError, match="eta"):
        zd.gd_controller(fj_linear, 10, eta=0)
    with pytest.raises(zd.RelativeDegreeError):
        zd.zd_controller(zd.AffineSystem(["x1", "x2"], ["-x1", 0], [0, 1], "x1"), 1)


def test_unknown_initial_state_name(fj_linear, ref4):
    loop = zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, 10), ref4)
    with pytest.raises(zd.ArgumentError, match="unknown state 'x9'"):
        zd.simulate(loop, [0, 1], X0={"x9": 1.0})
    with pytest.raises(zd.ArgumentError, match=r"has shape \(3,\)"):
        zd.simulate(loop, [0, 1], X0=[0, 0, 0])
    x = zd.initial_state(loop, {"plant_x2": 0.5, "x3": 0.1})
    np.testing.assert_allclose(x, [0, 0.5, 0.1, 0])


def test_unknown_input_name_and_bad_times(fj_linear, ref4):
    loop = zd.closed_loop(
        fj_linear, zd.zd_controller(fj_linear, 10), ref4, disturbance=True
    )
    with pytest.raises(zd.ArgumentError, match="unknown input"):
        zd.simulate(loop, [0, 1], inputs={"w": 1.0})
    with pytest.raises(ValueError, match="increasing"):
        zd.simulate(loop, [1, 0])
    with pytest.raises(ValueError, match="unknown backend"):
        zd.simulate(loop, [0, 1], backend="gpu")


def test_loop_wiring_errors(fj_linear, ref4):
    ctrl = zd.zd_controller(fj_linear, 10)
    with pytest.raises(ModelError, match="distinct"):
        zd.closed_loop(fj_linear, ctrl, zd.reference(REF1, 4, name="zd"))
    with pytest.raises(ModelError, match=r"reads yd\[4\] but reference ref stops"):
        zd.closed_loop(fj_linear, ctrl, zd.reference(REF1, 2))


def test_zgd_law_for_y2_is_derived_not_printed(fj_nonlinear, fj_symbols):
    """Errata (eqs. 22-26): the derived ZGD law is not the printed one."""
    s = fj_symbols
    x1, x2, x3, x4 = s["x1"], s["x2"], s["x3"], s["x4"]
    ki = s["K_m"] * s["K_g"] / (s["R_m"] * s["J_h"])
    eta = 100.0
    ctrl = zd.zgd_controller(fj_nonlinear, [2, 3], eta)
    y0, y1, y2 = ctrl.design.reference_symbols
    c1, c2 = 5, 6  # (z + 2)(z + 3) = z^2 + 5 z + 6
    u = ctrl.sym_states[0]
    half = eq23_bracket(s)
    # by hand: L_f h2 = 2(x1 x2 + x3 x4), L_f^2 h2 = 2 half, L_G L_f h2 = 2 ki(x1 - x3)
    J = 2 * half + c1 * 2 * (x1 * x2 + x3 * x4) + c2 * (x1**2 + x3**2)
    J -= y2 + c1 * y1 + c2 * y0
    a = 2 * ki * (x1 - x3)
    law = ctrl.design.dynamics[0]
    assert ctrl.design.law == u
    assert sp.simplify(law - (-eta * a * (a * u + J))) == 0
    # eq. (26) as printed: half of every plant term but c_no2 h2 and y_d terms kept
    J_printed = half + c1 * (x1 * x2 + x3 * x4) + c2 * (x1**2 + x3**2)
    J_printed -= y2 + c1 * y1 + c2 * y0
    printed = -eta * ki * (x1 - x3) * (ki * (x1 - x3) * u + J_printed)
    # not a constant multiple of it: the ratio changes from one point to another
    values = fj_nonlinear.params
    ratios = []
    for point in ((0.3, 0.1, -0.2, 0.4, 0.5), (0.1, -0.3, 0.4, 0.2, -1.0)):
        at = dict(zip((x1, x2, x3, x4, u), point, strict=True)) | values
        at |= {y0: 0.2, y1: 0.1, y2: -0.1}
        ratios.append(float(law.subs(at) / printed.subs(at)))
    assert abs(ratios[0] - ratios[1]) > 1e-3 * abs(ratios[0])
