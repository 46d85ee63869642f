"""No verdict that depends on how a model is written (issue 20, numeric verdicts).

Expected values come from outside the structure analysis: the transfer
function's own relative degree and ``control.zeros`` for float realizations
in random coordinates, ``sympy.solve`` substitutions and hand derivations for
the zero sets, the physics of the models (a mass matrix is positive
definite) for the determinants.
"""

import itertools
import re
import time

import control as ct
import numpy as np
import pytest
import scipy.linalg
import scipy.stats
import sympy as sp

import zdcontrol as zd
from zdcontrol.blocks.guards import advice
from zdcontrol.model.cases import classify_decoupling
from zdcontrol.model.couplings import numeric_coupling_scale
from zdcontrol.model.numeric import LambdifiedModel
from zdcontrol.plants import flexible_joint
from zdcontrol.plants.arms import ARM, _rigid, _symbols
from zdcontrol.symbolic.scale import (
    EPS,
    TOLERANCE,
    first_coupling,
    markov_scale,
    relative_rank,
    smallness,
)

X1, X2, X3 = sp.symbols("x1:4", real=True)
K = sp.Symbol("k", integer=True)
N = sp.Symbol("n", integer=True)


def affine(ss, name="plant"):
    """An AffineSystem with the float matrices of a state-space model."""
    A, B, C = (np.asarray(M, dtype=float) for M in (ss.A, ss.B, ss.C))
    n, m = B.shape
    x = sp.Matrix(sp.symbols(f"x1:{n + 1}", real=True))
    f = list(sp.Matrix(A.tolist()) * x)
    G = [[float(v) for v in row] for row in B] if m > 1 else list(B[:, 0])
    h = list(sp.Matrix(C.tolist()) * x)
    p = len(h)
    return zd.AffineSystem(
        list(x),
        f,
        G,
        h if p > 1 else h[0],
        name=name,
        inputs=None if m == 1 else [f"u{j}" for j in range(m)],
        outputs=None if p == 1 else [f"y{i}" for i in range(p)],
    )


def rotated(ss, seed):
    T = scipy.stats.ortho_group.rvs(ss.nstates, random_state=seed)
    return ct.similarity_transform(ss, T)


def modal(ss):
    w, V = np.linalg.eig(np.asarray(ss.A))
    assert np.all(np.abs(np.imag(w)) == 0)
    return ct.similarity_transform(ss, np.linalg.inv(np.real(V)))


def tf_degree(tf):
    num = np.trim_zeros(np.ravel(tf.num[0][0]), "f")
    return len(np.ravel(tf.den[0][0])) - len(num)


# -- float realizations in random coordinates -------------------------------------
ISSUE_TF = ct.tf([1, -1], np.poly([-1, -2, -3]))


@pytest.mark.parametrize("seed", range(20))
def test_issue_realization_in_rotated_coordinates(seed):
    """(s - 1)/((s + 1)(s + 2)(s + 3)): degree 2 and one zero at +1 in each of
    20 random orthogonal coordinates, where C B is rounding (~1e-16)."""
    sys_ = affine(rotated(ct.ss(ISSUE_TF), seed))
    rd = sys_.relative_degree()
    assert rd.degree == tf_degree(ISSUE_TF) == 2
    assert rd.case == 1
    z = sys_.zero_dynamics()
    np.testing.assert_allclose(z.eigenvalues, ct.zeros(ISSUE_TF), rtol=1e-8)
    assert z.minimum_phase is False
    c_b = (rotated(ct.ss(ISSUE_TF), seed).C @ rotated(ct.ss(ISSUE_TF), seed).B).item()
    if c_b != 0:
        assert "zero relative to its data scale" in rd.statement
        assert "treated as 0" in rd.statement


DRIVE = {"Jm": 0.01, "Jl": 0.05, "k": 20.0, "cm": 0.1, "cl": 0.05}


def two_mass_drive():
    """A motor driving a load through a shaft (inertias J_m, J_l, stiffness k,
    dampings c_m, c_l): motor torque in, load angle out."""
    Jm, Jl, k, cm, cl = DRIVE.values()
    A = [[0, 1, 0, 0], [-k / Jm, -cm / Jm, k / Jm, 0], [0, 0, 0, 1]]
    A.append([k / Jl, 0, -k / Jl, -cl / Jl])
    return ct.ss(A, [[0], [1 / Jm], [0], [0]], [[0, 0, 1, 0]], 0)


@pytest.mark.parametrize("seed", range(10))
def test_four_state_drive_in_rotated_coordinates(seed):
    """By hand, theta_l / tau = k / ((J_m s^2 + c_m s + k)(J_l s^2 + c_l s + k) -
    k^2): a constant numerator over a quartic, relative degree 4, no zeros."""
    Jm, Jl, k, cm, cl = DRIVE.values()
    den = np.polysub(np.polymul([Jm, cm, k], [Jl, cl, k]), [k**2])
    tf = ct.tf([k], den)
    np.testing.assert_allclose(
        ct.ss2tf(two_mass_drive()).poles(), tf.poles(), atol=1e-9
    )
    sys_ = affine(rotated(two_mass_drive(), seed))
    rd = sys_.relative_degree()
    assert rd.degree == tf_degree(tf) == 4 and rd.case == 1
    assert sys_.zero_dynamics().dimension == 0


TRANSFER = [
    ([2.0, 1.0], [-0.5, -2.0]),  # degree 1, zero -1/2
    ([1.0, -0.5, -3.0], [-1.0, -1.5, -2.0, -3.0]),  # degree 2, zeros -1.5, 2
    ([1.0, 2.0], [-1.0, -2.5, -3.0, -4.0, -5.0]),  # degree 4, zero -2
    ([0.5, 1.5, -2.0], [-0.7, -1.2, -2.0, -2.9, -3.3, -4.1]),  # degree 4
    ([1.0, -2.0, 1.0, 3.0], [-0.6, -1.1, -1.9, -2.4, -3.1]),  # degree 2
]


@pytest.mark.parametrize("realize", [ct.ss, ct.tf2ss], ids=["ss", "tf2ss"])
@pytest.mark.parametrize("coordinates", ["rotated-1", "rotated-2", "modal"])
@pytest.mark.parametrize(("num", "poles"), TRANSFER)
def test_realizations_match_their_transfer_function(realize, coordinates, num, poles):
    tf = ct.tf(num, np.poly(poles))
    base = realize(tf)
    ss = modal(base) if coordinates == "modal" else rotated(base, len(poles) + 7)
    if coordinates == "rotated-2":
        ss = rotated(base, 1000 + len(num))
    sys_ = affine(ss)
    rd = sys_.relative_degree()
    assert rd.degree == tf_degree(tf)
    z = sys_.zero_dynamics()
    expected = np.sort_complex(ct.zeros(tf))
    np.testing.assert_allclose(np.sort_complex(z.eigenvalues), expected, rtol=1e-6)


def test_mimo_realization_degrees_and_rank():
    """Two SISO channels, states rotated and inputs mixed: degrees (2, 2); with
    the second output twice the first the rank is 1 (rounding is not rank)."""
    a = ct.tf2ss(ISSUE_TF)
    b = ct.tf2ss(ct.tf([2.0], np.poly([-1.5, -2.5])))
    A = scipy.linalg.block_diag(a.A, b.A)
    B = scipy.linalg.block_diag(a.B, b.B)
    C = scipy.linalg.block_diag(a.C, b.C)
    for seed in range(2):
        Q = scipy.stats.ortho_group.rvs(5, random_state=seed)
        R = scipy.stats.ortho_group.rvs(2, random_state=seed + 50)
        vrd = affine(ct.ss(Q @ A @ Q.T, Q @ B @ R, C @ Q.T, 0)).vector_relative_degree()
        assert vrd.degrees == (2, 2) and vrd.rank == 2 and vrd.case == 1
        twice = np.vstack([C[0], 2 * C[0]]) @ Q.T
        with pytest.raises(zd.RelativeDegreeError, match="rank 1 < 2"):
            affine(ct.ss(Q @ A @ Q.T, Q @ B @ R, twice, 0)).vector_relative_degree()


def test_a_small_coupling_that_is_data_is_kept():
    """(1e-9 s + 1)/((s + 1)(s + 2)) in companion form: C B = 1e-9 is one
    product, not a cancellation: relative degree 1."""
    tf = ct.tf([1e-9, 1.0], np.poly([-1.0, -2.0]))
    rd = affine(ct.tf2ss(tf)).relative_degree()
    assert rd.degree == 1
    assert float(rd.decoupling) == pytest.approx(1e-9)
    tiny = zd.AffineSystem(["x1", "x2"], ["x2", 0], ["b", 1], "x1", {"b": 1e-20})
    assert tiny.relative_degree().degree == 1


def test_rounding_terms_of_a_kept_coupling_are_dropped():
    """L_G h = 0.08 + (0.1*0.1 + 0.1*0.2 - 0.1*0.3) x1 = 0.08 + 6.9e-18 x1: the
    x1 term is rounding; kept, it would put a false DBZ set at x1 = -1.2e16."""
    sys_ = zd.AffineSystem(
        ["x1", "x2", "x3"],
        ["x2", "x3", "-x1"],
        ["0.1 + 0.1*x1", "0.2 + 0.2*x1", "0.5 - 0.3*x1"],
        "0.1*x1 + 0.1*x2 + 0.1*x3",
    )
    rd = sys_.relative_degree()
    assert (rd.degree, rd.case, rd.dbz_set) == (1, 1, None)
    assert float(rd.decoupling) == pytest.approx(0.08)
    assert "the terms in x1 are rounding" in rd.statement


def test_rounding_only_output_has_no_relative_degree():
    """f = 0 and C B rounding: the input never reaches the output."""
    sys_ = zd.AffineSystem(
        ["x1", "x2", "x3"], [0, 0, 0], [0.1, 0.2, -0.3], "0.1*x1 + 0.1*x2 + 0.1*x3"
    )
    with pytest.raises(zd.RelativeDegreeError, match="zero relative to its data"):
        sys_.relative_degree()


# -- the scale helpers against hand values ------------------------------------------
def test_markov_scale_is_the_sum_of_the_sensitivities():
    """c A B with c = (1, 2), A = [[1, -1], [3, 2]], B = (1, 1), by hand:
    c A = (7, 3), A B = (0, 5); |c| |A B| + |c A| |B| + |c| |A| |B| = 10 + 10 + 7."""
    A = np.array([[1.0, -1.0], [3.0, 2.0]])
    B = np.array([[1.0], [1.0]])
    c = np.array([1.0, 2.0])
    assert markov_scale(A, B, c, 1) == pytest.approx([10.0 + 10.0 + 12.0])
    assert first_coupling(A, B, np.array([1.0, -1.0])) == 1  # c B = 0, c A B = -5


def test_relative_rank_and_smallness():
    assert relative_rank([[1.0, 2.0], [2.0, 4.0 + 4e-16]], np.full((2, 2), 2.0)) == 1
    assert relative_rank([[1.0, 2.0], [2.0, 4.001]], np.full((2, 2), 2.0)) == 2
    assert smallness([3 * EPS], [1.0]).zero
    assert not smallness([2 * TOLERANCE], [1.0]).zero
    assert not smallness([1e-30], [0.0]).zero


# -- the same arm written three ways ------------------------------------------------
def arm(way: str) -> zd.AffineSystem:
    """Spong's two-link arm, M(q) ddq + C dq + g = tau, accelerations written
    with LUsolve or inv(), with named or float parameters."""
    s = _symbols()
    q = sp.symbols("q1 q2", real=True)
    dq = sp.symbols("dq1 dq2", real=True)
    tau = sp.symbols("tau1 tau2", real=True)
    M, C, g = _rigid(s, q, dq, "horizontal")
    rhs = sp.Matrix(tau) - C * sp.Matrix(dq) - g
    values = {s[name]: value for name, value in ARM.items()}
    params = values
    if way.startswith("float"):
        M, rhs, params = M.xreplace(values), rhs.xreplace(values), None
    acc = M.LUsolve(rhs) if way.endswith("LUsolve") else M.inv() * rhs
    return zd.AffineSystem.from_dynamics(
        [*q, *dq], [*dq, *acc], list(tau), list(q), params
    )


@pytest.mark.parametrize("way", ["float-LUsolve", "float-inv", "named-LUsolve"])
def test_arm_written_three_ways_gives_one_verdict_quickly(way):
    """det A = det M(q)^-1 = 1/det M(q) > 0: Case I however M^-1 is written."""
    plant = arm(way)
    start = time.process_time()
    vrd = plant.vector_relative_degree()
    elapsed = time.process_time() - start
    assert elapsed < 5.0, elapsed
    assert vrd.degrees == (2, 2) and vrd.rank == 2
    assert (vrd.case, vrd.singular_set) == (1, None)
    assert "never vanishes" in vrd.statement and len(vrd.statement) < 800
    # the record's determinant is 1 / det M(q) (sympy's det of the mass matrix)
    symbols = _symbols()
    q = sp.symbols("q1 q2", real=True)
    mass = _rigid(symbols, q, (0, 0), "horizontal")[0]
    det_mass = mass.det().xreplace({symbols[k]: v for k, v in ARM.items()})
    for angle in (-2.0, 0.3, 1.7):
        at = {plant.states[1]: angle}
        record = float(plant.numeric(vrd.determinant).xreplace(at))
        exact = float(det_mass.xreplace({q[1]: angle}))
        assert record * exact == pytest.approx(1.0, rel=1e-9)


# -- scaled plants -------------------------------------------------------------------
def scaled(plant, d, sigma, tau, output_scale=1.0):
    """The plant in states z = D^-1 x, input v = u / sigma, time s = t / tau,
    output y / output_scale: dz/ds = tau D^-1 (f(Dz) + G(Dz) sigma v)."""
    z = sp.symbols(f"z1:{plant.nstates + 1}", real=True)
    D = [sp.Rational(repr(v)) for v in d]
    back = {x: Di * zi for x, Di, zi in zip(plant.states, D, z, strict=True)}
    t, s_ = sp.Rational(repr(tau)), sp.Rational(repr(sigma))
    f = [t * fi.xreplace(back) / Di for fi, Di in zip(plant.f, D, strict=True)]
    G = [t * s_ * gi.xreplace(back) / Di for gi, Di in zip(plant.G, D, strict=True)]
    h = plant.h.xreplace(back) / sp.Rational(repr(output_scale))
    return zd.AffineSystem(list(z), f, G, h, params=dict(plant.params))


SCALES = [
    ((1.0, 1.0, 1.0, 1.0), 1.0, 1.0),
    ((1e-9, 1e-9, 1e-9, 1e-9), 1e-9, 1e-9),
    ((1e9, 1e9, 1e9, 1e9), 1e9, 1e9),
    ((1e-9, 1e3, 1e9, 1.0), 1e9, 1e-3),
    ((1e6, 1e-6, 1e-3, 1e9), 1e-9, 1e9),
]


@pytest.mark.parametrize(("d", "sigma", "tau"), SCALES)
def test_scaled_flexible_joint_keeps_its_verdicts(d, sigma, tau):
    linear = scaled(flexible_joint(), d, sigma, tau, output_scale=1e-6)
    rd = linear.relative_degree()
    assert (rd.degree, rd.case, rd.dbz_set) == (4, 1, None)
    nonlinear = scaled(flexible_joint(output="nonlinear"), d, sigma, tau)
    rd = nonlinear.relative_degree()
    assert (rd.degree, rd.case) == (2, 2)
    z1, z3 = nonlinear.states[0], nonlinear.states[2]
    (condition,) = rd.dbz_set  # x1 = x3, i.e. d1 z1 = d3 z3
    ratio = sp.Rational(repr(d[2])) / sp.Rational(repr(d[0]))
    assert sp.simplify(sp.solve(condition, z1)[0] - ratio * z3) == 0


@pytest.mark.parametrize(("d", "sigma", "tau"), SCALES)
def test_scaled_float_realization_keeps_degree_and_zeros(d, sigma, tau):
    """A rotated realization of the issue's plant, scaled: degree 2, zero at
    +1/tau (time scaled by tau)."""
    plant = affine(rotated(ct.ss(ISSUE_TF), 4))
    sys_ = scaled(plant, d[:3], sigma, tau, output_scale=d[3])
    rd = sys_.relative_degree()
    assert (rd.degree, rd.case) == (2, 1)
    z = sys_.zero_dynamics()
    assert z.minimum_phase is False
    if len(set(d[:3])) == 1:  # states scaled alike: the linear algebra stays
        np.testing.assert_allclose(z.eigenvalues, [tau * 1.0], rtol=1e-6)


@pytest.mark.parametrize("inertia", [2e7, 1.0, 2e-7])
def test_spacecraft_axis_is_case_one_at_any_inertia(inertia):
    """J theta'' = u: L_G L_f h = 1/J, a non-zero constant (5e-8 for J = 2e7)."""
    axis = zd.AffineSystem(["th", "w"], ["w", 0], [0, "1/J"], "th", {"J": inertia})
    rd = axis.relative_degree()
    assert (rd.degree, rd.case) == (2, 1)
    assert float(axis.numeric(rd.decoupling)) == pytest.approx(1.0 / inertia)


# -- zero sets of sums -----------------------------------------------------------------
SUMS = [
    # (expression, its exact zero set, by hand)
    (sp.sin(X1) ** 2 + X2**2, [sp.And(sp.Eq(X1, K * sp.pi), sp.Eq(X2, 0))]),
    (
        2 - sp.cos(X1) - sp.cos(X2),
        [sp.And(sp.Eq(X1, 2 * K * sp.pi), sp.Eq(X2, 2 * N * sp.pi))],
    ),
    (X1**2 + (X2 - 1) ** 2, [sp.And(sp.Eq(X1, 0), sp.Eq(X2, 1))]),
    (sp.cosh(X1) - 1 + X2**2, [sp.And(sp.Eq(X1, 0), sp.Eq(X2, 0))]),
    (sp.Abs(X1) + sp.Abs(X2 - 1), [sp.And(sp.Eq(X1, 0), sp.Eq(X2, 1))]),
    (sp.sin(X1) ** 2 + (X1 - X2) ** 2, [sp.And(sp.Eq(X1, K * sp.pi), sp.Eq(X1, X2))]),
    (X1**4 + X2**2 - 2 * X2 + 1, [sp.And(sp.Eq(X1, 0), sp.Eq(X2, 1))]),
    (
        1 - sp.cos(X1) + X2**2 * (2 + sp.sin(X3)),
        [sp.And(sp.Eq(X1, 2 * K * sp.pi), sp.Eq(X2, 0))],
    ),
    ((X1 - X2) ** 2 + (X2 - X3) ** 2, [sp.And(sp.Eq(X1, X3), sp.Eq(X2, X3))]),
    (
        sp.sin(X1) ** 2 + sp.cos(X2) ** 2,
        [sp.And(sp.Eq(X1, K * sp.pi), sp.Eq(X2, N * sp.pi + sp.pi / 2))],
    ),
    (
        1 + sp.sin(X1) + X2**4,
        [sp.And(sp.Eq(X1, 2 * K * sp.pi + 3 * sp.pi / 2), sp.Eq(X2, 0))],
    ),
    (X1**2 * X2**2 + (X1 - 1) ** 2, [sp.And(sp.Eq(X1, 1), sp.Eq(X2, 0))]),
]


def on_the_set(condition, rng):
    """A few states of a condition: integers and free states chosen, the rest
    solved for with sympy."""
    eqs = [condition] if isinstance(condition, sp.Eq) else list(condition.args)
    integers = sorted({s for e in eqs for s in e.free_symbols if s.is_integer}, key=str)
    points = []
    for _ in range(3):
        chosen = {s: int(rng.integers(-3, 4)) for s in integers}
        exprs = [(e.lhs - e.rhs).xreplace(chosen) for e in eqs]
        (solution,) = sp.solve(exprs, [X1, X2, X3], dict=True)
        free = {x: sp.Rational(int(rng.integers(-9, 10)), 4) for x in (X1, X2, X3)}
        free = {x: v for x, v in free.items() if x not in solution}
        point = {x: v.xreplace(free) for x, v in solution.items()} | free
        points.append(point)
    return points


@pytest.mark.parametrize(("expr", "expected"), SUMS)
def test_zero_sets_of_sums_are_exact(expr, expected):
    case, dbz, statement = classify_decoupling(expr, [X1, X2, X3], {})
    assert case == 2, statement
    assert set(dbz) == set(expected)
    rng = np.random.default_rng(7)
    for condition in dbz:
        for point in on_the_set(condition, rng):
            assert sp.simplify(expr.xreplace(point)) == 0, point
    assert "no real zero" not in statement


@pytest.mark.parametrize(
    "expr",
    [
        3 - sp.cos(X1) - sp.cos(X2),
        X1**2 - 2 * X1 * X2 + 2 * X2**2 + 1,  # (x1 - x2)^2 + x2^2 + 1
        sp.exp(X1) + X2**2,
        sp.cosh(X1) + sp.sin(X2) ** 2,  # >= 1
        sp.Abs(X1) + 2 + sp.sin(X2),  # >= 1
    ],
)
def test_sums_bounded_away_from_zero_are_case_one(expr):
    case, dbz, statement = classify_decoupling(expr, [X1, X2], {})
    assert (case, dbz) == (1, None), statement


# -- statements never contradict their sample ---------------------------------------
def lattice_zero(expr, xs):
    """A state on the lattice of multiples of pi/2 where expr is exactly 0."""
    steps = (0, sp.pi / 2, sp.pi, -sp.pi / 2)
    for point in itertools.product(steps, repeat=len(xs)):
        if sp.simplify(expr.xreplace(dict(zip(xs, point, strict=True)))) == 0:
            return point
    return None


@pytest.mark.parametrize(
    "expr",
    [
        1 - sp.cos(X1) * sp.cos(X2),
        X1**2 + X2**2 - 2 * X1 * X2 * sp.cos(X3),  # 0 at the origin
        X1**2 + X2**2 - 2 * X1 * X2 * sp.cos(X3) + 1,  # >= 1 (by hand), undecided
        sp.sin(X1) * sp.exp(X2) + X1**3 * sp.cos(X3),
        sp.cos(X1 * X2) - 1 + X3**2,
    ],
)
def test_statement_never_contradicts_its_sample(expr):
    xs = [X1, X2, X3]
    case, dbz, statement = classify_decoupling(expr, xs, {})
    witness = lattice_zero(expr, xs)
    if witness is not None:
        assert case == 2, (witness, statement)
    if case is None:
        assert "undecided" in statement and dbz is None
        # the state it names as nearest to 0 gives the value it names
        found = re.search(r"nearest to 0: (\S+) at ([^)]*)\)", statement)
        value = float(found.group(1))
        state = {}
        for item in found.group(2).split(", "):
            name, number = item.split(" = ")
            state[sp.Symbol(name, real=True)] = float(number)
        assert float(expr.xreplace(state)) == pytest.approx(value, rel=0.05)
        assert value > 0 and "positive there" in statement
    assert "no real zero found" not in statement


def test_a_term_too_large_to_normalise_gets_a_numeric_statement():
    """(x1 + x2 + x3 + 2)^30 + 1 expands to more than 4000 terms: sampled."""
    big = (X1 + X2 + X3 + 2) ** 30 + 1
    start = time.process_time()
    case, dbz, statement = classify_decoupling(big, [X1, X2, X3], {})
    assert time.process_time() - start < 5.0
    assert (case, dbz) == (None, None)
    assert statement.startswith("= (x1 + x2 + x3 + 2)**30 + 1: numeric")
    assert "at 2" in statement and "not proved" in statement


# -- numeric models: the same rule at their sample states ----------------------------
@pytest.mark.parametrize(("num", "poles"), TRANSFER[:3])
def test_numeric_twin_of_a_rotated_realization(num, poles):
    """A numeric model sees only numbers: its couplings are compared with the
    products of its last step; the degree is the transfer function's."""
    tf = ct.tf(num, np.poly(poles))
    twin = LambdifiedModel(affine(rotated(ct.tf2ss(tf), 7)))
    vrd = twin.vector_relative_degree()
    assert vrd.degrees == (tf_degree(tf),)
    if tf_degree(tf) > 1:
        assert "zero relative to its data scale" in vrd.statement
        assert "numeric, at 16 states" in vrd.statement


def test_numeric_coupling_scale_is_the_size_of_the_products():
    """C B = 0 in exact numbers; in floats 0.1 + 0.2 - 0.3 = 5.6e-17 with
    products 0.1, 0.2, 0.3, each moved by C and by B: scale 1.2 (by hand)."""
    plant = zd.AffineSystem(
        ["x1", "x2", "x3"],
        ["x2", "x3", "-x1"],
        [1.0, 1.0, 1.0],
        "0.1*x1 + 0.2*x2 - 0.3*x3",
    )
    twin = LambdifiedModel(plant)
    assert numeric_coupling_scale(twin, 0, 0, np.zeros(3)) == pytest.approx([1.2])
    assert twin.vector_relative_degree().degrees == plant.relative_degree().degrees


def test_numeric_rank_relative_to_its_scale():
    """Two outputs whose rows differ by rounding only: rank 1, not 2."""
    h2 = "0.1*x1 + 0.2*x1 + 0.3*x2"  # 0.30000000000000004*x1 + 0.3*x2
    plant = zd.AffineSystem(
        ["x1", "x2"], [0, 0], [[1.0, 0.0], [0.0, 1.0]], ["0.3*x1 + 0.3*x2", h2]
    )
    assert float(plant.lie_coupling(1, 0)[0]) != float(plant.lie_coupling(0, 0)[0])
    with pytest.raises(zd.RelativeDegreeError, match="rank 1 < 2"):
        LambdifiedModel(plant).vector_relative_degree()


def test_numeric_case_without_a_stated_case_says_numeric():
    class Unstated(LambdifiedModel):
        def decoupling_case(self):
            return None

    vrd = Unstated(zd.plants.two_link_arm()).vector_relative_degree()
    assert vrd.case is None
    assert "numeric, not proved" in vrd.statement and "> 0 at all 16" in vrd.statement


# -- guards of plants far from unit scale ---------------------------------------------
def _spacecraft():
    # J = 2e7 kg m^2, so a = 1/J = 5e-8, written as a float constant
    return zd.AffineSystem(["th", "om"], ["om", 0], [0, 5e-8], "th", inputs=["M"])


def _crane():
    # a 50 t cart: a = 1/m = 2e-5; a 1 m step asks for ~1e6 N at once
    return zd.AffineSystem(["p", "v"], ["v", 0], [0, 1 / 5e4], "p", inputs=["F"])


@pytest.mark.parametrize("make", [_spacecraft, _crane], ids=["spacecraft", "crane"])
@pytest.mark.parametrize("twin", [False, True], ids=["symbolic", "numeric"])
def test_case_one_plants_far_from_unit_scale(make, twin):
    plant = make()
    model = LambdifiedModel(plant) if twin else plant
    vrd = model.vector_relative_degree()
    assert vrd.degrees == (2,) and vrd.case == 1
    assert "Case II" not in vrd.statement
    ctrl = zd.zd_controller(model, [10.0, 10.0])
    assert ctrl.settings["umax"] == np.inf
    assert "Case II" not in advice(ctrl.design) and "zgd" not in advice(ctrl.design)
    t = np.linspace(0, 2, 21)
    x0 = {plant.state_names[0]: 1.0}
    loop = zd.closed_loop(model, ctrl, zd.reference(0, 2))
    resp = zd.simulate(loop, t, X0=x0, backend="control" if twin else "auto")
    hand = (1 + 10 * t) * np.exp(-10 * t)  # (D + 10)^2 e = 0, e(0) = 1, e'(0) = 0
    np.testing.assert_allclose(resp.outputs[2], hand, atol=1e-6)
    command = abs(resp.outputs[3, 0])
    assert command == pytest.approx(100 / float(plant.G[1]), rel=1e-9)  # by hand
