"""The symbolic core (AffineSystem, Lie derivatives, eq. 5) and the flexible joint."""

import control as ct
import numpy as np
import pytest
import sympy as sp
from conftest import eq23_bracket, hand_rhs, simplify_zero
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import zdcontrol as zd
from zdcontrol import AffineSystem, ModelError, RelativeDegreeError


# -- the paper's plant -------------------------------------------------------
def test_linear_output_relative_degree_four_case_one(fj_linear, fj_symbols):
    s = fj_symbols
    rd = fj_linear.relative_degree()
    assert rd.degree == 4
    assert rd.case == 1
    assert rd.dbz_set is None
    expected = s["K_s"] * s["K_m"] * s["K_g"] / (s["R_m"] * s["J_h"] * s["J_l"])
    assert sp.simplify(rd.decoupling - expected) == 0
    # 1.61 * 0.00767 * 70 / (2.6 * 0.0021 * 0.0059), by hand: 26833.33
    assert float(fj_linear.numeric(rd.decoupling)) == pytest.approx(26833.33, abs=0.01)
    for k in range(3):
        assert fj_linear.lie_g(k) == 0


def test_nonlinear_output_relative_degree_two_case_two(fj_nonlinear, fj_symbols):
    s = fj_symbols
    rd = fj_nonlinear.relative_degree()
    assert rd.degree == 2
    assert rd.case == 2
    expected = 2 * s["K_m"] * s["K_g"] * (s["x1"] - s["x3"]) / (s["R_m"] * s["J_h"])
    assert sp.simplify(rd.decoupling - expected) == 0
    assert rd.dbz_set == [sp.Eq(s["x1"], s["x3"])]


def _hand_lie_fj(s):
    """L_f^k h1 (k = 0..4) and L_f^k h2 (k = 0..2), derived by hand."""
    x1, x2, x3, x4 = s["x1"], s["x2"], s["x3"], s["x4"]
    Ks, Jh, Jl = s["K_s"], s["J_h"], s["J_l"]
    kb = s["K_m"] ** 2 * s["K_g"] ** 2 / (s["R_m"] * Jh)
    mgh = s["m"] * s["g"] * s["h"]
    sn, cs = sp.sin(x1 + x3), sp.cos(x1 + x3)
    h1 = [
        x1 + x3,
        x2 + x4,
        -Ks / Jl * x3 + mgh / Jl * sn,
        -Ks / Jl * x4 + mgh / Jl * (x2 + x4) * cs,
        -mgh / Jl * (x2 + x4) ** 2 * sn
        + (Ks**2 / (Jh * Jl) + Ks**2 / Jl**2) * x3
        - Ks * mgh / Jl**2 * sn
        - kb * Ks / Jl * x2
        - Ks * mgh / Jl**2 * x3 * cs
        + mgh**2 / Jl**2 * sn * cs,
    ]
    h2 = [x1**2 + x3**2, 2 * (x1 * x2 + x3 * x4), 2 * eq23_bracket(s)]
    return h1, h2


def test_lie_derivatives_match_hand_derivation(fj_linear, fj_nonlinear, fj_symbols):
    h1, h2 = _hand_lie_fj(fj_symbols)
    for k, expected in enumerate(h1):
        assert simplify_zero(fj_linear.lie_f(k) - expected), k
    for k, expected in enumerate(h2):
        assert simplify_zero(fj_nonlinear.lie_f(k) - expected), k


def test_paper_eq23_misses_a_factor_two(fj_nonlinear, fj_symbols):
    """Errata: the paper's printed L_f^2 h2 (eq. 23) is half the derivation."""
    printed = eq23_bracket(fj_symbols)
    assert not simplify_zero(fj_nonlinear.lie_f(2) - printed)
    assert simplify_zero(fj_nonlinear.lie_f(2) - 2 * printed)


def test_paper_eq20_misprint_ks_squared(fj_linear, fj_symbols):
    """Errata: eq. (20) prints K_m^2 K_s^2 K_s where K_m^2 K_g^2 K_s is right."""
    s = fj_symbols
    x2 = s["x2"]
    coeff = sp.Poly(fj_linear.lie_f(4), x2).coeff_monomial(x2)
    right = (
        -(s["K_m"] ** 2) * s["K_g"] ** 2 * s["K_s"] / (s["R_m"] * s["J_h"] * s["J_l"])
    )
    wrong = -(s["K_m"] ** 2) * s["K_s"] ** 3 / (s["R_m"] * s["J_h"] * s["J_l"])
    # the x2-linear coefficient also holds mgh terms multiplied by trig functions
    trig_free = coeff.subs({s["m"]: 0})
    assert sp.simplify(trig_free - right) == 0
    assert sp.simplify(trig_free - wrong) != 0


def test_table1_defaults(fj_linear, table1):
    assert fj_linear.param_values == table1
    assert table1["g"] == -9.81


def test_flexible_joint_custom_output_and_params(fj_symbols):
    s = fj_symbols
    plant = zd.plants.flexible_joint(params={"J_l": 0.007}, output=s["x1"])
    assert plant.param_values["J_l"] == 0.007
    assert plant.relative_degree().degree == 2
    with pytest.raises(zd.ArgumentError, match="unknown name 'Jl'"):
        zd.plants.flexible_joint(params={"Jl": 1.0})
    with pytest.raises(ModelError, match="g must be < 0"):
        zd.plants.flexible_joint(params={"g": 9.81})


# -- generic systems -----------------------------------------------------------
def test_scalar_linear_plant_relative_degree_one():
    sys = AffineSystem(["x"], ["-a*x"], ["b"], "x", params={"a": 2.0, "b": 3.0})
    rd = sys.relative_degree()
    assert rd.degree == 1
    assert rd.decoupling == sp.Symbol("b", real=True)
    assert rd.case == 1


def test_pendulum_like_plant():
    sys = AffineSystem(
        ["th", "om"], ["om", "-k*sin(th)"], [0, "1 + th**2"], "th", params={"k": 9.8}
    )
    rd = sys.relative_degree()
    th = sys.states[0]
    assert rd.degree == 2
    assert sp.simplify(rd.decoupling - (1 + th**2)) == 0
    assert rd.case == 1  # 1 + th^2 > 0 on R^2


def test_pendulum_plant_ships():
    assert zd.plants.pendulum().relative_degree().degree == 2


def test_chain_of_three_integrators():
    sys = AffineSystem(["x1", "x2", "x3"], ["x2", "x3", 0], [0, 0, 1], "x1")
    rd = sys.relative_degree()
    assert (rd.degree, rd.decoupling, rd.case) == (3, 1, 1)
    assert sys.lie_f(2) == sys.states[2]


def test_output_never_reached_raises():
    sys = AffineSystem(["x1", "x2"], ["-x1", 0], [0, 1], "x1")
    with pytest.raises(RelativeDegreeError, match="never affects"):
        sys.relative_degree()


def test_case_two_generic_zero_set():
    sys = AffineSystem(["x1", "x2"], ["x2", 0], [0, "x1 - 1"], "x1")
    rd = sys.relative_degree()
    assert rd.case == 2
    assert rd.dbz_set == [sp.Eq(sys.states[0], 1)]


def test_multi_input_lie_g_is_a_row():
    sys = AffineSystem(["x1", "x2"], [0, 0], [[1, 0], [0, 1]], "x1 + x2")
    assert sys.ninputs == 2
    assert sys.lie_g(0) == sp.Matrix([[1, 1]])
    assert sys.inputs == ("u[0]", "u[1]")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"f": ["x2"]}, "f has 1 entries"),
        ({"g": [0, 1, 0]}, "G has 3 rows"),
        ({"f": ["x2", "-k*x1 - c*x2"]}, "unknown name 'c'"),
        (
            {"f": ["x2", sp.Symbol("c") * sp.Symbol("x1", real=True)]},
            "neither a state nor a",
        ),
        ({"params": {"k": None}}, "has no value"),
        ({"params": {"k": "abc"}}, "numeric value"),
        ({"params": {"k": float("inf")}}, "finite"),
        ({"params": {"k": 1.0, "x1": 2.0}}, "duplicate name"),
        ({"h": "x1 + t"}, "depends on time"),
        ({"h": "x1 +"}, "cannot parse"),
    ],
)
def test_bad_models_raise_model_error(kwargs, match):
    args = {
        "states": ["x1", "x2"],
        "f": ["x2", "-k*x1"],
        "g": [0, 1],
        "h": "x1",
        "params": {"k": 1.0},
    }
    args.update(kwargs)
    with pytest.raises(ModelError, match=match):
        AffineSystem(**args)


def test_model_error_is_a_value_error():
    with pytest.raises(ValueError):
        AffineSystem(["x"], ["y"], [1], "x")


def test_from_dynamics_affine_and_not():
    sys = AffineSystem.from_dynamics(
        ["x1", "x2"], ["x2", "-sin(x1) + cos(x1)*u"], ["u"], "x1"
    )
    x1 = sys.states[0]
    assert sys.G == sp.Matrix([0, sp.cos(x1)])
    assert sys.f[1] == -sp.sin(x1)
    with pytest.raises(ModelError, match="not affine in the input u"):
        AffineSystem.from_dynamics(["x"], ["-x + u**2"], ["u"], "x")
    with pytest.raises(ModelError, match="not affine"):
        AffineSystem.from_dynamics(["x"], ["sin(u)"], ["u"], "x")


def test_with_params_and_unknown(fj_linear):
    other = fj_linear.with_params(K_s=2.0)
    assert other.param_values["K_s"] == 2.0
    assert fj_linear.param_values["K_s"] == 1.61
    with pytest.raises(zd.ArgumentError, match="unknown name 'Q'"):
        fj_linear.with_params(Q=1.0)


# -- coefficients of eq. (5) -------------------------------------------------
def test_zd_coefficients_match_expanded_product():
    # (z+1)(z+2)(z+3)(z+4) = z^4 + 10 z^3 + 35 z^2 + 50 z + 24, by hand
    assert zd.zd_coefficients([1, 2, 3, 4]) == (10.0, 35.0, 50.0, 24.0)
    # repeated roots: (z+5)^2 = z^2 + 10 z + 25
    assert zd.zd_coefficients([5, 5], degree=2) == (10.0, 25.0)


@pytest.mark.parametrize(
    ("lams", "match"),
    [
        ([1, 2, 3], "got 3 lambda"),
        ([1, 2, 0, 4], "finite and > 0"),
        ([1, -2, 3, 4], "finite and > 0"),
        ([1, 2, float("nan"), 4], "finite and > 0"),
    ],
)
def test_zd_coefficients_validation(lams, match):
    with pytest.raises(zd.DesignError, match=match):
        zd.zd_coefficients(lams, degree=4)


# -- the python-control block -------------------------------------------------
def test_to_iosys_signals(fj_linear):
    block = fj_linear.to_iosys()
    assert block.state_labels == ["x1", "x2", "x3", "x4"]
    assert block.input_labels == ["u"]
    assert block.output_labels == ["y", "x1", "x2", "x3", "x4"]
    assert set(block.params) == set(fj_linear.param_values)


def test_to_iosys_matches_hand_written_rhs(fj_linear, table1):
    block = fj_linear.to_iosys()
    T = np.linspace(0, 3, 301)
    x0 = [0.1, 0.0, -0.05, 0.2]
    u = 0.5
    resp = ct.input_output_response(
        block,
        T,
        u * np.ones_like(T),
        x0,
        solve_ivp_method="LSODA",
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12},
    )
    ref = solve_ivp(
        lambda t, x: hand_rhs(x, u, table1),
        (0, 3),
        x0,
        t_eval=T,
        method="LSODA",
        rtol=1e-10,
        atol=1e-12,
    )
    np.testing.assert_allclose(resp.states, ref.y, atol=1e-7)
    np.testing.assert_allclose(resp.outputs[0], ref.y[0] + ref.y[2], atol=1e-7)


def test_to_iosys_params_override_at_simulation(fj_linear, table1):
    block = fj_linear.to_iosys()
    x = np.array([0.3, 0.1, -0.2, 0.4])
    override = {"J_l": 0.0071, "K_s": 1.3}
    got = block.dynamics(0.0, x, [0.2], params=override)
    np.testing.assert_allclose(got, hand_rhs(x, 0.2, table1 | override), rtol=1e-12)


def test_linearize_and_operating_point(fj_linear):
    block = fj_linear.to_iosys()
    op = ct.find_operating_point(block, np.zeros(4), 0.0)
    np.testing.assert_allclose(op.states, 0.0, atol=1e-9)
    xeq = [0.2, 0.0, -0.1, 0.0]
    A, B, C = fj_linear.jacobians(xeq, [0.0])
    lin = ct.linearize(block, xeq, 0.0)
    np.testing.assert_allclose(lin.A, np.array(A, dtype=float), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(lin.B, np.array(B, dtype=float), rtol=1e-6)
    np.testing.assert_allclose(lin.C[0], np.array(C, dtype=float)[0], atol=1e-8)


def test_latex_display(fj_linear):
    text = fj_linear._repr_latex_()
    assert text.startswith("$") and text.endswith("$")
    assert "K_{s}" in text and "J_{h}" in text


@settings(max_examples=50, deadline=None, derandomize=True)
@given(st.lists(st.floats(0.01, 50.0), min_size=1, max_size=6))
def test_zd_coefficients_equal_numpy_poly(lams):
    """Second method: numpy's polynomial from the roots -lambda_i."""
    expected = np.poly(-np.asarray(lams))[1:]
    np.testing.assert_allclose(zd.zd_coefficients(lams), expected, rtol=1e-10)
