"""Textbook systems from outside the project, with answers derived by hand.

Each test states the model as printed in the book, derives the Lie
derivatives, the relative degree, the decoupling term and its zero set by hand
in the comments, and checks zdcontrol against those hand results.
"""

import numpy as np
import pytest
import sympy as sp

from zdcontrol import AffineSystem, RelativeDegreeError


def same(a, b, symbols, points=5):
    """a == b checked at seeded random real points (a second method)."""
    rng = np.random.default_rng(7)
    fa = sp.lambdify(symbols, a)
    fb = sp.lambdify(symbols, b)
    for _ in range(points):
        p = rng.uniform(-2, 2, len(symbols))
        if not np.isclose(float(fa(*p)), float(fb(*p)), rtol=1e-10, atol=1e-12):
            return False
    return True


def test_khalil_pendulum():
    """Khalil, Nonlinear Systems, the pendulum of Sec. 1.2.1 driven by a torque.

    m l^2 th'' = -m g l sin(th) - k l^2 th' + T; x1 = th, x2 = th', y = x1.
    By hand: L_G h = 0; L_f h = x2; L_G L_f h = 1/(m l^2), a positive constant:
    r = 2, Case I. L_f^2 h = -(g/l) sin x1 - (k/m) x2.
    """
    sys = AffineSystem(
        ["x1", "x2"],
        ["x2", "-g/l*sin(x1) - k/m*x2"],
        [0, "1/(m*l**2)"],
        "x1",
        params={"g": 9.81, "l": 0.5, "k": 0.1, "m": 2.0},
    )
    x1, x2 = sys.states
    g, length, k, m = sys.params
    assert sys.lie_g(0) == 0
    assert sys.lie_f(1) == x2
    assert sp.simplify(sys.lie_f(2) - (-g / length * sp.sin(x1) - k / m * x2)) == 0
    rd = sys.relative_degree()
    assert rd.degree == 2 and rd.case == 1 and rd.dbz_set is None
    assert sp.simplify(rd.decoupling - 1 / (m * length**2)) == 0
    assert "non-zero constant" in rd.statement


def test_khalil_field_controlled_dc_motor():
    """Khalil, Nonlinear Systems (3rd ed.), the field-controlled DC motor.

    x1' = -a x1 + u, x2' = -b x2 + k - c x1 x3, x3' = theta x1 x2, y = x3.
    By hand: L_G h = dh/dx1 = 0; L_f h = theta x1 x2;
    L_G L_f h = d(theta x1 x2)/dx1 = theta x2, zero on x2 = 0: r = 2, Case II,
    DBZ set {x2 = 0} (Khalil: relative degree 2 on the region x2 != 0).
    L_f^2 h = theta x2 (-a x1) + theta x1 (-b x2 + k - c x1 x3).
    """
    sys = AffineSystem(
        ["x1", "x2", "x3"],
        ["-a*x1", "-b*x2 + k - c*x1*x3", "theta*x1*x2"],
        [1, 0, 0],
        "x3",
        params={"a": 60.0, "b": 0.5, "c": 40.0, "k": 100.0, "theta": 0.1},
    )
    x1, x2, x3 = sys.states
    a, b, c, k, th = sys.params
    assert sys.lie_g(0) == 0
    assert sys.lie_f(1) == th * x1 * x2
    hand = th * x2 * (-a * x1) + th * x1 * (-b * x2 + k - c * x1 * x3)
    assert sp.expand(sys.lie_f(2) - hand) == 0
    rd = sys.relative_degree()
    assert rd.degree == 2 and rd.case == 2
    assert sp.simplify(rd.decoupling - th * x2) == 0
    assert rd.dbz_set == [sp.Eq(x2, 0)]


def test_hauser_sastry_kokotovic_ball_and_beam():
    """Hauser, Sastry, Kokotovic (1992), the ball and beam.

    x1' = x2, x2' = B (x1 x4^2 - G sin x3), x3' = x4, x4' = u, y = x1.
    By hand: L_G h = 0, L_f h = x2, L_G L_f h = 0 (x2 does not depend on x4),
    L_f^2 h = B (x1 x4^2 - G sin x3), L_G L_f^2 h = d/dx4 = 2 B x1 x4.
    r = 3 where x1 x4 != 0; the decoupling term vanishes on the union of
    {x1 = 0} and {x4 = 0} (both factors): Case II. This is the paper's
    example of a system without a well-defined relative degree at the origin.
    """
    sys = AffineSystem(
        ["x1", "x2", "x3", "x4"],
        ["x2", "B*(x1*x4**2 - G*sin(x3))", "x4", 0],
        [0, 0, 0, 1],
        "x1",
        params={"B": 0.7143, "G": 9.81},
    )
    x1, _, x3, x4 = sys.states
    B, G = sys.params
    assert sys.lie_g(0) == 0 and sys.lie_g(1) == 0
    assert sp.expand(sys.lie_f(2) - B * (x1 * x4**2 - G * sp.sin(x3))) == 0
    rd = sys.relative_degree()
    assert rd.degree == 3 and rd.case == 2
    assert sp.simplify(rd.decoupling - 2 * B * x1 * x4) == 0
    assert set(rd.dbz_set) == {sp.Eq(x1, 0), sp.Eq(x4, 0)}


def test_spong_flexible_joint_link_output():
    """Spong (1987), the single-link flexible-joint robot.

    I q1'' + M g L sin q1 + k (q1 - q2) = 0, J q2'' - k (q1 - q2) = u,
    x = (q1, q1', q2, q2'), y = q1 (the link angle).
    By hand: L_f h = x2, L_f^2 h = -(MgL/I) sin x1 - (k/I)(x1 - x3),
    L_f^3 h = -(MgL/I) cos(x1) x2 - (k/I)(x2 - x4),
    L_G L_f^3 h = (k/I)(1/J) = k/(I J) > 0: r = 4 = n, Case I (the model is
    feedback linearizable, Spong's result).
    """
    sys = AffineSystem(
        ["x1", "x2", "x3", "x4"],
        ["x2", "-MgL/I*sin(x1) - k/I*(x1 - x3)", "x4", "k/J*(x1 - x3)"],
        [0, 0, 0, "1/J"],
        "x1",
        params={"MgL": 10.0, "I": 1.0, "J": 1.0, "k": 100.0},
    )
    x1, x2, _, x4 = sys.states
    mgl, inertia, j, k = sys.params
    for order in range(3):
        assert sys.lie_g(order) == 0
    hand3 = -mgl / inertia * sp.cos(x1) * x2 - k / inertia * (x2 - x4)
    assert sp.expand(sys.lie_f(3) - hand3) == 0
    rd = sys.relative_degree()
    assert rd.degree == 4 and rd.case == 1
    assert sp.simplify(rd.decoupling - k / (inertia * j)) == 0


def test_slotine_li_input_output_linearization_example():
    """Slotine & Li, Applied Nonlinear Control, the example of Sec. 6.1.

    x1' = sin x2 + (x2 + 1) x3, x2' = x1^5 + x3, x3' = x1^2 + u, y = x1.
    By hand: y' = sin x2 + (x2 + 1) x3 (no u: L_G h = 0);
    y'' = (x1^5 + x3)(x3 + cos x2) + (x2 + 1)(x1^2 + u), so
    L_G L_f h = x2 + 1 (r = 2, singular on x2 = -1, as the book notes) and
    L_f^2 h = (x1^5 + x3)(x3 + cos x2) + (x2 + 1) x1^2.
    """
    sys = AffineSystem(
        ["x1", "x2", "x3"],
        ["sin(x2) + (x2 + 1)*x3", "x1**5 + x3", "x1**2"],
        [0, 0, 1],
        "x1",
    )
    x1, x2, x3 = sys.states
    hand2 = (x1**5 + x3) * (x3 + sp.cos(x2)) + (x2 + 1) * x1**2
    assert sp.expand(sys.lie_f(2) - hand2) == 0
    rd = sys.relative_degree()
    assert rd.degree == 2 and rd.case == 2
    assert sp.expand(rd.decoupling - (x2 + 1)) == 0
    assert rd.dbz_set == [sp.Eq(x2, -1)]


def test_isidori_sum_of_squares_decoupling():
    """A decoupling term x1^2 + x2^2 (the planar example of Isidori, Sec. 4.1).

    x1' = x2, x2' = (x1^2 + x2^2) u, y = x1: L_G L_f h = x1^2 + x2^2, which
    for real states vanishes only at x1 = x2 = 0 (not on x1 = +-i x2): r = 2,
    Case II with the single point as DBZ set; the relative degree is not
    defined at the origin, which is Isidori's definition "at a point".
    """
    sys = AffineSystem(["x1", "x2"], ["x2", 0], [0, "x1**2 + x2**2"], "x1")
    x1, x2 = sys.states
    rd = sys.relative_degree()
    assert rd.degree == 2 and rd.case == 2
    assert rd.dbz_set == [sp.And(sp.Eq(x1, 0), sp.Eq(x2, 0))]


@pytest.mark.parametrize(
    ("g2", "reason"),
    [
        # x^2 - x + 1 = (x - 1/2)^2 + 3/4 >= 3/4: no real root
        ("x1**2 - x1 + 1", "no real root"),
        # 2 + sin(x1) >= 1
        ("2 + sin(x1)", "bounded away"),
        # 1/(2 - cos^2 x2): numerator 1, never zero
        ("1/(2 - cos(x2)**2)", "never vanishes"),
        # exp is positive
        ("exp(x1) + x2**2", "one sign"),
    ],
)
def test_decoupling_positive_everywhere_is_case_one(g2, reason):
    sys = AffineSystem(["x1", "x2"], ["x2", 0], [0, g2], "x1")
    rd = sys.relative_degree()
    assert rd.degree == 2
    assert rd.case == 1 and rd.dbz_set is None
    assert reason in rd.statement


def test_periodic_zero_set_is_stated_as_a_family():
    """x2' = cos(x1) u: L_G L_f h = cos x1 = 0 at x1 = pi/2 + k pi, k integer."""
    sys = AffineSystem(["x1", "x2"], ["x2", 0], [0, "cos(x1)"], "x1")
    x1 = sys.states[0]
    k = sp.Symbol("k", integer=True)
    rd = sys.relative_degree()
    assert rd.case == 2
    assert rd.dbz_set == [sp.Eq(x1, sp.pi / 2 + k * sp.pi)]
    assert "for every integer k" in rd.statement


def test_exact_zero_sets():
    """x1 - 0.5 vanishes at x1 = 1/2 exactly; x1^2 - 2 at -sqrt(2), sqrt(2)."""
    half = AffineSystem(["x1", "x2"], ["x2", 0], [0, "x1 - 0.5"], "x1")
    x1 = half.states[0]
    assert half.relative_degree().dbz_set == [sp.Eq(x1, sp.Rational(1, 2))]
    root = AffineSystem(["x1", "x2"], ["x2", 0], [0, "x1**2 - 2"], "x1")
    assert root.relative_degree().dbz_set == [
        sp.Eq(root.states[0], -sp.sqrt(2)),
        sp.Eq(root.states[0], sp.sqrt(2)),
    ]


def test_double_integrator_with_unreachable_output():
    """x1' = x2, x2' = u, y = x2 - x2 + 0*x1 + 1 = 1: the input never reaches y."""
    sys = AffineSystem(["x1", "x2"], ["x2", 0], [0, 1], "1 + x2 - x2")
    with pytest.raises(RelativeDegreeError, match="never affects"):
        sys.relative_degree()


def test_hand_lie_derivatives_agree_numerically():
    """Slotine-Li's L_f^2 h equals the library's at random points (second method)."""
    sys = AffineSystem(
        ["x1", "x2", "x3"],
        ["sin(x2) + (x2 + 1)*x3", "x1**5 + x3", "x1**2"],
        [0, 0, 1],
        "x1",
    )
    x1, x2, x3 = sys.states
    hand2 = (x1**5 + x3) * (x3 + sp.cos(x2)) + (x2 + 1) * x1**2
    assert same(sys.lie_f(2), hand2, [x1, x2, x3])
