"""Integral-enhanced ZD, ZG switching, regularized ZD: hand-derived expectations."""

import warnings

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import zdcontrol as zd

X = sp.Symbol("x", real=True)
X1, X2 = sp.symbols("x1 x2", real=True)
PATH1 = "pi*sin(t)/4 + pi/4"
#: a = L_G L_f^3 h1 = K_s K_m K_g / (R_m J_h J_l) with Table 1
A_FJ = 1.61 * 0.00767 * 70 / (2.6 * 0.0021 * 0.0059)


@pytest.fixture(scope="module")
def plant():
    return zd.plants.flexible_joint()


@pytest.fixture(scope="module")
def scalar():
    """x' = 1 + x u, y = x: a = x vanishes at x = 0 (Case II), and the drift
    pushes the state off the DBZ set; yd = 2 + sin t stays away from it."""
    return zd.AffineSystem([X], [1], [[X]], X, name="sc")


def _steady(resp, t0):
    return float(np.max(np.abs(resp.outputs[2][resp.time >= t0])))


def test_integral_law_by_hand():
    """Double integrator, lambdas (1, 2, 3): e'' + 6 e' + 11 e + 6 xi = 0."""
    di = zd.AffineSystem([X1, X2], [X2, 0], [[0], [1]], X1, name="di")
    ctrl = zd.zd_controller(di, [1, 2, 3], integral=True)
    yd0, yd1, yd2 = ctrl.design.reference_symbols
    xi = ctrl.design.states[0]
    hand = -(6 * (X2 - yd1) + 11 * (X1 - yd0) + 6 * xi - yd2)
    assert sp.simplify(ctrl.design.law - hand) == 0
    assert ctrl.state_labels == ["xi"] and ctrl.design.kind == "izd"
    assert r"\xi" in ctrl._repr_latex_()


def test_plain_zd_offset_is_a_d_over_lambda4(plant):
    """P(s) E = a D: a constant d leaves e = a d / c_4 = a d / lambda^4."""
    loop = zd.closed_loop(
        plant, zd.zd_controller(plant, 10), zd.reference(PATH1, 4), disturbance=True
    )
    resp = zd.simulate(loop, np.linspace(0, 8, 81), inputs={"d": 0.5})
    assert resp.outputs[2, -1] == pytest.approx(A_FJ * 0.5 / 1e4, rel=1e-6)


@pytest.mark.parametrize("backend", ["auto", "control"])
def test_integral_zd_rejects_a_constant_disturbance(plant, backend):
    ctrl = zd.zd_controller(plant, 10, integral=True)
    loop = zd.closed_loop(plant, ctrl, zd.reference(PATH1, 4), disturbance=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.FallbackWarning)
        resp = zd.simulate(
            loop, np.linspace(0, 8, 401), inputs={"d": 0.5}, backend=backend
        )
    assert _steady(resp, 6.0) <= 1e-6
    # xi settles where c_5 xi = a d, i.e. xi -> a d / lambda^5
    assert resp.states[4, -1] == pytest.approx(A_FJ * 0.5 / 1e5, rel=1e-4)


def test_integral_zd_rejects_a_constant_error_in_the_law(plant):
    """u = law + 0.3 is the same as d = 0.3; plain ZD keeps a d / lambda^4."""
    izd = zd.zd_controller(plant, 10, integral=True)
    d = izd.design
    biased = zd.controller_block(
        d.zd,
        d.law + 0.3,
        states=d.states,
        dynamics=d.dynamics,
        state_names=d.state_names,
        kind="izd",
        name="biased",
    )
    resp = zd.simulate(
        zd.closed_loop(plant, biased, zd.reference(PATH1, 4)), np.linspace(0, 8, 401)
    )
    assert _steady(resp, 6.0) <= 1e-6


def test_integral_zd_ramp_disturbance_error_is_a_k_over_lambda5(plant):
    """d = k t: E = a k / (s P_5(s)), so e -> a k / lambda^5 (final value)."""
    k, errors = 0.1, []
    for lam in (10.0, 15.0, 20.0):
        ctrl = zd.zd_controller(plant, lam, integral=True)
        loop = zd.closed_loop(plant, ctrl, zd.reference(PATH1, 4), disturbance=True)
        resp = zd.simulate(loop, np.linspace(0, 10, 101), inputs={"d": lambda t: k * t})
        errors.append(resp.outputs[2, -1])
        assert errors[-1] == pytest.approx(A_FJ * k / lam**5, rel=1e-4)
    assert errors[0] > errors[1] > errors[2] > 0


@pytest.mark.parametrize("backend", ["auto", "control"])
def test_integral_zd_keeps_the_dbz_guard(scalar, backend):
    """A block with a state keeps ZD's guard on a(x) = x."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        izd = zd.zd_controller(scalar, 5, integral=True)
    loop = zd.closed_loop(scalar, izd, zd.reference("2 + sin(t)", 1))
    with pytest.raises(zd.SingularityError) as info:
        zd.simulate(loop, np.linspace(0, 1, 11), X0={"x": 0.0}, backend=backend)
    assert info.value.t == 0.0


def test_integral_zgd_rejects_a_constant_disturbance(plant):
    ctrl = zd.integral_zgd_controller(plant, 10, eta=1e-5)
    loop = zd.closed_loop(plant, ctrl, zd.reference("pi/4", 4), disturbance=True)
    resp = zd.simulate(loop, np.linspace(0, 8, 81), inputs={"d": 0.5})
    assert abs(resp.outputs[2, -1]) <= 1e-6
    assert ctrl.state_labels == ["u", "xi"]


@pytest.mark.parametrize("backend", ["auto", "control"])
def test_zg_leaves_the_dbz_set_and_tracks(scalar, backend):
    ref = zd.reference("2 + sin(t)", 1)
    t = np.linspace(0, 8, 801)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        plain = zd.closed_loop(scalar, zd.zd_controller(scalar, 5), ref)
    with pytest.raises(zd.SingularityError):
        zd.simulate(plain, t, X0={"x": 0.0}, backend=backend)
    zg = zd.zg_controller(scalar, 5, eta=100.0, delta=0.5)
    loop = zd.closed_loop(scalar, zg, ref)
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.FallbackWarning)
        resp = zd.simulate(loop, t, X0={"x": 0.0}, backend=backend)
    x = resp.outputs[4]
    # on the set a = 0, u = v = 0 and dv/dt = 0, so x leaves it at x' = 1
    assert x[1] / t[1] == pytest.approx(1.0, rel=1e-3)
    assert np.all(np.isfinite(resp.outputs))
    assert _steady(resp, 4.0) < 1e-6


def test_zg_backends_agree(scalar):
    zg = zd.zg_controller(scalar, 5, eta=100.0, delta=0.5)
    loop = zd.closed_loop(scalar, zg, zd.reference("2 + sin(t)", 1))
    t = np.linspace(0, 3, 301)
    a = zd.simulate(loop, t, X0={"x": 0.0}, backend="auto")
    b = zd.simulate(loop, t, X0={"x": 0.0}, backend="control")
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=1e-6, atol=1e-7)


def test_zg_is_the_zd_law_away_from_the_set(plant):
    """For the flexible joint's y1, |a| = 26833 > delta: u = -J / a exactly."""
    zg = zd.zg_controller(plant, 10, eta=1e-5, delta=1.0)
    zdc = zd.zd_controller(plant, 10)
    assert sp.simplify(zg.design.numeric(zg.design.law - zdc.design.law)) == 0


def test_regularized_law_is_finite_on_the_dbz_set(scalar):
    rzd = zd.regularized_zd_controller(scalar, 5, epsilon=1e-2)
    # inputs x, yd0, yd1: on x = 0 the law is -0 * J / epsilon = 0
    assert float(rzd.output(0, [], [0.0, 2.0, 1.0])[0]) == 0.0
    u = rzd.output(0, [], [1e-3, 2.0, 1.0])[0]
    J = 1 + 5 * (1e-3 - 2.0) - 1.0
    assert u == pytest.approx(-1e-3 * J / (1e-6 + 1e-2), rel=1e-12)


def test_regularized_error_grows_with_epsilon_as_the_reduced_equation(scalar):
    """e' + 5 e = epsilon J / (x^2 + epsilon), J = 1 + 5 e - yd' (hand), a
    scalar ODE integrated separately; the error is about proportional to
    epsilon."""
    ref = zd.reference("2 + sin(t)", 1)
    t = np.linspace(0, 10, 1001)
    peaks = []
    for eps in (1e-3, 1e-2, 1e-1):
        loop = zd.closed_loop(scalar, zd.regularized_zd_controller(scalar, 5, eps), ref)
        with warnings.catch_warnings():
            warnings.simplefilter("error", zd.FallbackWarning)
            resp = zd.simulate(loop, t, X0={"x": 0.0})
        e = resp.outputs[2]

        def reduced(tt, z, eps=eps):
            x = 2 + np.sin(tt) + z[0]
            return [-5 * z[0] + eps * (1 + 5 * z[0] - np.cos(tt)) / (x**2 + eps)]

        sol = solve_ivp(
            reduced, (5, 10), [e[500]], t_eval=t[500:], rtol=1e-11, atol=1e-14
        )
        np.testing.assert_allclose(e[500:], sol.y[0], atol=1e-7)
        peaks.append(np.abs(e[500:]).max())
    assert peaks[0] < peaks[1] < peaks[2]
    assert 8 < peaks[1] / peaks[0] < 12 and 8 < peaks[2] / peaks[1] < 12


VARIANTS = {
    "izd": lambda p: zd.zd_controller(p, 10, integral=True),
    "ftzd": lambda p: zd.zd_controller(p, 10, activation="sign-bi-power"),
    "izd-ps": lambda p: zd.zd_controller(
        p, 10, integral=True, activation="power-sigmoid"
    ),
    "zg": lambda p: zd.zg_controller(p, 10, eta=1e-5, delta=1.0),
    "rzd": lambda p: zd.regularized_zd_controller(p, 10, epsilon=1e3),
    "izgd": lambda p: zd.integral_zgd_controller(p, 10, eta=1e-5),
}


@pytest.mark.parametrize("make", VARIANTS.values(), ids=list(VARIANTS))
def test_every_variant_fuses_and_matches_python_control(plant, make):
    ctrl = make(plant)
    loop = zd.closed_loop(
        plant,
        ctrl,
        zd.reference("0.1*sin(t)", 4),
        disturbance=True,
        params={"K_s": 1.61 * 0.9},
    )
    t = np.linspace(0, 1, 101)
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.FallbackWarning)
        fused = zd.simulate(loop, t, inputs={"d": 0.1}, backend="auto")
    assert fused.info.backend in ("python", "numba")
    ref = zd.simulate(loop, t, inputs={"d": 0.1}, backend="control")
    np.testing.assert_allclose(fused.outputs, ref.outputs, rtol=1e-5, atol=1e-6)
    assert ctrl._repr_latex_().startswith("$")
