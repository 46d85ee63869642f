"""Bad inputs to the symbolic layer: each raises a typed error with a useful message.

Every case is ``(callable, exception class, message fragment)``; the class is
a ZDControlError subclass and the fragment names the problem or the fix.
"""

import control as ct
import numpy as np
import pytest
import scipy.linalg
import scipy.stats
import sympy as sp

import zdcontrol as zd
from zdcontrol import (
    AffineSystem,
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    ExpressionError,
    ModelError,
    ReferenceSignalError,
    RelativeDegreeError,
    ZDControlError,
)
from zdcontrol.blocks.reference import parse_path
from zdcontrol.design.lambdas import check_lambdas
from zdcontrol.model.affine import require_siso
from zdcontrol.model.cases import classify_decoupling
from zdcontrol.plants import flexible_joint, pendulum
from zdcontrol.symbolic.lie import is_zero, tidy

FJ = flexible_joint()
X = sp.Symbol("x", real=True)
K = sp.Symbol("k")


def rounding_rank_system():
    """Two outputs, the second twice the first, in rotated float coordinates:
    the decoupling matrix has rank 1 although rounding makes it look full."""
    a = ct.tf2ss(ct.tf([1, -1], np.poly([-1, -2, -3])))
    b = ct.tf2ss(ct.tf([2.0], np.poly([-1.5, -2.5])))
    A = scipy.linalg.block_diag(a.A, b.A)
    B = scipy.linalg.block_diag(a.B, b.B)
    c = scipy.linalg.block_diag(a.C, b.C)[0]
    Q = scipy.stats.ortho_group.rvs(5, random_state=0)
    R = scipy.stats.ortho_group.rvs(2, random_state=50)
    x = sp.Matrix(sp.symbols("x1:6", real=True))
    return AffineSystem(
        list(x),
        list(sp.Matrix((Q @ A @ Q.T).tolist()) * x),
        (Q @ B @ R).tolist(),
        list(sp.Matrix(np.vstack([c, 2 * c]) @ Q.T) * x),
        inputs=["u1", "u2"],
        outputs=["y1", "y2"],
    )


def model(**changes):
    args = {
        "states": ["x1", "x2"],
        "f": ["x2", "-k*x1"],
        "g": [0, 1],
        "h": "x1",
        "params": {"k": 1.0},
    }
    args.update(changes)
    return lambda: AffineSystem(**args)


CASES = [
    # states
    (model(states="x1"), ArgumentTypeError, "states must be a list"),
    (model(states=[]), ModelError, "at least one state"),
    (model(states=["x1", 3]), ArgumentTypeError, "got int 3"),
    (model(states=["x1", "x[2]"]), ModelError, "not a valid name"),
    (model(states=["x1", "x 2"]), ModelError, "not a valid name"),
    (model(states=["x1", "lambda"]), ModelError, "not a valid name"),
    (model(states=["x1", "t"]), ModelError, "reserved"),
    (model(states=["x1", "sin"]), ModelError, "reserved"),
    (model(states=["x1", "pi"]), ModelError, "reserved"),
    (model(states=["x1", "E"]), ModelError, "reserved"),
    (model(states=["x1", "exp"]), ModelError, "reserved"),
    (model(states=["x1", "_in0"]), ModelError, "starts with '_'"),
    (model(states=["x1", "x1"]), ModelError, "duplicate name"),
    (model(states=["x1", "y"], f=["y", "-k*x1"]), ModelError, "output signal"),
    (model(states=["x1", "u"], f=["u", "-k*x1"]), ModelError, "an input signal"),
    (model(states=["x1", "x2"], inputs=["x2"]), ModelError, "an input signal"),
    (model(output="x1"), ModelError, "output signal"),
    (model(inputs=["u", "v"]), ModelError, "1 column(s) but 2 input names"),
    (model(inputs=[""]), ArgumentTypeError, "non-empty strings"),
    (model(output=""), ArgumentTypeError, "non-empty str"),
    (model(output="u"), ModelError, "also an input name"),
    (model(name=3), ArgumentTypeError, "name must be a str"),
    # f, G, h
    (model(f="x2"), ArgumentTypeError, "f must be a list"),
    (model(f=["x2"]), ModelError, "f has 1 entries"),
    (model(f=["x2", None]), ExpressionError, "NoneType"),
    (model(f=["x2", "-k*x1 + t"]), ModelError, "depends on time"),
    (model(f=["x2", "I*x1"]), ExpressionError, "complex"),
    (model(f=["x2", sp.I * sp.Symbol("x1", real=True)]), ExpressionError, "imaginary"),
    (model(f=["x2", "x1 > 0"]), ExpressionError, "comparison"),
    (model(f=["x2", sp.Symbol("x1", real=True) > 0]), ExpressionError, "relation"),
    (model(f=["x2", sp.Integral(X, X)]), ExpressionError, "integral"),
    (model(f=["x2", sp.Function("F")(X)]), ExpressionError, "undefined function"),
    (model(f=["x2", sp.gamma(X)]), ExpressionError, "gamma"),
    (model(f=["x2", sp.oo]), ExpressionError, "infinite"),
    (model(f=["x2", sp.nan]), ExpressionError, "NaN"),
    (model(f=["x2", float("nan")]), ExpressionError, "not finite"),
    (model(f=["x2", 1 + 2j]), ExpressionError, "complex"),
    (model(f=["x2", "k*x1 + c"]), ExpressionError, "unknown name 'c'"),
    (model(f=["x2", sp.Symbol("x1") * 2]), ModelError, "assumptions differ"),
    (model(g=1), ModelError, "G must be a list of 2 entries"),
    (model(g="1"), ModelError, "G must be a list"),
    (model(g=[0, 1, 0]), ModelError, "G has 3 rows"),
    (model(g=[[0, 1], [1]]), ModelError, "different lengths"),
    (model(g=[[0], 1]), ModelError, "mixes scalars and rows"),
    (model(g=[]), ModelError, "G is empty"),
    (model(g=[0, "u"]), ExpressionError, "unknown name 'u'"),
    (model(h=["x1"]), ExpressionError, "matrix or sequence"),
    (model(h=sp.Matrix([1, 2])), ExpressionError, "matrix"),
    (model(h="x1 +"), ExpressionError, "cannot parse"),
    (model(h="x1^2"), ExpressionError, "write ** for powers"),
    (model(h=sp.Eq(sp.Symbol("x1", real=True), 0)), ExpressionError, "relation"),
    # params
    (model(params=[1.0]), ArgumentTypeError, "params must be a dict"),
    (model(params={"k": None}), ModelError, "has no value"),
    (model(params={"k": "1.0"}), ModelError, "real numeric value"),
    (model(params={"k": True}), ModelError, "real numeric value"),
    (model(params={"k": 1j}), ModelError, "real numeric value"),
    (model(params={"k": float("nan")}), ModelError, "must be finite"),
    (model(params={"k": np.inf}), ModelError, "must be finite"),
    (model(params={"k": sp.I}), ModelError, "real numeric value"),
    (model(params={"k": 1.0, "x1": 2.0}), ModelError, "duplicate name"),
    (model(params={"t": 1.0}), ModelError, "reserved"),
    (model(params={3: 1.0}), ArgumentTypeError, "parameter name"),
    # from_dynamics
    (
        lambda: AffineSystem.from_dynamics(["x"], ["-x + u**2"], ["u"], "x"),
        ModelError,
        "not affine in the input u",
    ),
    (
        lambda: AffineSystem.from_dynamics(["x"], ["u"], ["x"], "x"),
        ModelError,
        "duplicate name",
    ),
    (
        lambda: AffineSystem.from_dynamics(["x"], ["u"], ["u[0]"], "x"),
        ModelError,
        "not a valid name",
    ),
    (
        lambda: AffineSystem.from_dynamics(["x"], ["u"], ["u"], "x + u"),
        ExpressionError,
        "unknown name 'u'",
    ),
    (
        lambda: AffineSystem.from_dynamics(["x"], "u", ["u"], "x"),
        ArgumentTypeError,
        "F must be a list",
    ),
    # methods
    (lambda: FJ.with_params(Q=1.0), ArgumentError, "unknown name 'Q'"),
    (lambda: FJ.with_params(K_s="1.61"), ArgumentTypeError, "must be a real number"),
    (lambda: FJ.with_params(K_s=float("nan")), ArgumentError, "finite"),
    (lambda: FJ.with_params([1.0], K_s=1.0), ArgumentTypeError, "must be a dict"),
    (lambda: FJ.with_params([1.0]), ArgumentTypeError, "must be a dict"),
    (lambda: FJ.numeric("x1 + q"), ExpressionError, "unknown name 'q'"),
    (lambda: FJ.numeric("x1", params={"Q": 1}), ArgumentError, "unknown name 'Q'"),
    (lambda: FJ.numeric(None), ExpressionError, "NoneType"),
    (lambda: FJ.with_output("x5"), ExpressionError, "unknown name 'x5'"),
    (
        lambda: FJ.with_output("1").relative_degree(),
        RelativeDegreeError,
        "never affects",
    ),
    (
        lambda: FJ.with_output("x1").relative_degree() and FJ.lie_f(-1),
        ArgumentError,
        ">= 0",
    ),
    (lambda: FJ.lie_f(True), ArgumentTypeError, "got bool"),
    (lambda: FJ.lie_f(1.0), ArgumentTypeError, "must be an integer"),
    (lambda: FJ.lie_f(10**6), ArgumentError, "<= 50"),
    (lambda: FJ.lie_g("1"), ArgumentTypeError, "must be an integer"),
    (lambda: FJ.jacobians([0, 0]), ArgumentError, "xeq needs 4 entries"),
    (lambda: FJ.jacobians(["a", 0, 0, 0]), ArgumentTypeError, "xeq must be an array"),
    (lambda: FJ.jacobians(None, [np.nan]), ArgumentError, "NaN"),
    (lambda: FJ.to_iosys(params={"Q": 1.0}), ArgumentError, "unknown name 'Q'"),
    (lambda: FJ.to_iosys(params=[1.0]), ArgumentTypeError, "must be a dict"),
    (lambda: FJ.to_iosys(name=3), ArgumentTypeError, "name must be a str"),
    # plants
    (lambda: flexible_joint(params={"Jl": 1.0}), ArgumentError, "unknown name 'Jl'"),
    (lambda: flexible_joint(params={"K_s": "1.61"}), ArgumentTypeError, "got str"),
    (lambda: flexible_joint(params={"K_s": np.nan}), ArgumentError, "finite"),
    (lambda: flexible_joint(params={"K_s": -1.0}), ModelError, "K_s must be > 0"),
    (lambda: flexible_joint(params={"g": 9.81}), ModelError, "g must be < 0"),
    (
        lambda: flexible_joint(params=[("K_s", 1.0)]),
        ArgumentTypeError,
        "must be a dict",
    ),
    (lambda: flexible_joint(output="y1"), ExpressionError, "unknown name 'y1'"),
    (lambda: flexible_joint(output="x1 + x9"), ExpressionError, "x9"),
    (lambda: flexible_joint(output=None), ExpressionError, "NoneType"),
    (lambda: pendulum(params={"L": 1.0}), ArgumentError, "unknown name 'L'"),
    (lambda: pendulum(params={"g": None}), ArgumentTypeError, "real number"),
    # references
    (lambda: zd.reference(None, 2), ExpressionError, "NoneType"),
    (lambda: zd.reference("sin(t)", True), ArgumentTypeError, "got bool"),
    (lambda: zd.reference("sin(t)", -1), ArgumentError, ">= 0"),
    (lambda: zd.reference("sin(t)", 2.0), ArgumentTypeError, "integer"),
    (lambda: zd.reference("sin(t)", 10**9), ArgumentError, "<= 50"),
    (lambda: zd.reference("sin(t)", 2, name=3), ArgumentTypeError, "name must be"),
    (lambda: zd.reference("k*sin(t)", 2), ReferenceSignalError, "free symbols ['k']"),
    (lambda: zd.reference("sin(t) + I", 2), ExpressionError, "complex"),
    (lambda: zd.reference(sp.sin(sp.Symbol("t")) + sp.I, 2), ExpressionError, "imagin"),
    (lambda: zd.reference("Abs(t)", 2), ReferenceSignalError, "Abs"),
    (lambda: zd.reference("atan2(sin(t), cos(t))", 2), ReferenceSignalError, "atan2"),
    (lambda: zd.reference("sign(t - 1)", 1), ReferenceSignalError, "sign"),
    (lambda: zd.reference("Heaviside(t - 1)", 1), ReferenceSignalError, "Heaviside"),
    (lambda: zd.reference("floor(t)", 1), ReferenceSignalError, "floor"),
    (lambda: zd.reference("ceiling(t)", 1), ReferenceSignalError, "ceiling"),
    (lambda: zd.reference("Max(t, 1)", 1), ReferenceSignalError, "Max"),
    (lambda: zd.reference("Min(sin(t), 0)", 1), ReferenceSignalError, "Min"),
    (lambda: zd.reference(sp.frac(sp.Symbol("t")), 1), ReferenceSignalError, "frac"),
    (lambda: zd.reference(sp.Mod(sp.Symbol("t"), 2), 1), ReferenceSignalError, "Mod"),
    (
        lambda: zd.reference(
            sp.Piecewise((sp.Symbol("t"), sp.Symbol("t") > 1), (1, True)), 1
        ),
        ReferenceSignalError,
        "Piecewise",
    ),
    (lambda: zd.reference("t*Abs(t)", 1), ReferenceSignalError, "order 0 contains Abs"),
    (lambda: zd.reference("sqrt(t)", 1), ReferenceSignalError, "not finite at t = 0"),
    (lambda: zd.reference("log(t)", 0), ReferenceSignalError, "not finite"),
    (lambda: zd.reference("sin", 1), ExpressionError, "call it as sin"),
    (lambda: zd.reference(sp.Integral(X, X), 1), ExpressionError, "integral"),
    (lambda: parse_path(sp.Matrix([1])), ExpressionError, "matrix"),
    (lambda: zd.smooth_step("1"), ArgumentTypeError, "amplitude must be a real"),
    (lambda: zd.smooth_step(1.0, rate=0.0), ArgumentError, "rate must be > 0"),
    (lambda: zd.smooth_step(1.0, rate=np.nan), ArgumentError, "finite"),
    (lambda: zd.smooth_step(np.inf), ArgumentError, "finite"),
    (lambda: zd.smooth_step(1.0, order=-1), ArgumentError, ">= 0"),
    (lambda: zd.smooth_step(1.0, order=2.5), ArgumentTypeError, "integer"),
    # lie helpers
    (lambda: zd.lie_derivative("x", ["x"], ["x"], k=-1), ArgumentError, ">= 0"),
    (lambda: zd.lie_derivative("x", ["x"], ["x"], k=True), ArgumentTypeError, "bool"),
    (lambda: zd.lie_derivative("x", ["x", "1"], ["x"]), ArgumentError, "2 entries"),
    (lambda: zd.lie_derivative("x", "x", ["x"]), ArgumentTypeError, "field must"),
    (lambda: zd.lie_derivative("x", ["x"], "x"), ArgumentTypeError, "states must"),
    (lambda: zd.lie_derivative("y", ["x"], ["x"]), ExpressionError, "unknown name"),
    (lambda: is_zero("x - x"), ExpressionError, "string"),
    (lambda: tidy("x"), ExpressionError, "string"),
    (lambda: classify_decoupling("x", [X], {}), ExpressionError, "string"),
    (lambda: classify_decoupling(X**2 + sp.I, [X], {}), ExpressionError, "imaginary"),
    (lambda: classify_decoupling(X, "x", {}), ArgumentTypeError, "states must be"),
    (lambda: classify_decoupling(X, [X], [1.0]), ArgumentTypeError, "must be a dict"),
    (lambda: classify_decoupling(X, [X], {"k": 1.0}), ArgumentTypeError, "Symbol"),
    (lambda: classify_decoupling(X, [X], {K: np.nan}), ArgumentError, "finite"),
    (lambda: classify_decoupling(X, [X], {K: True}), ArgumentTypeError, "got bool"),
    # numbers: rounding is not structure
    (
        lambda: AffineSystem(
            ["x1", "x2", "x3"], [0, 0, 0], [0.1, 0.2, -0.3], "0.1*(x1 + x2 + x3)"
        ).relative_degree(),
        RelativeDegreeError,
        "zero relative to its data scale",
    ),
    (
        lambda: rounding_rank_system().vector_relative_degree(),
        RelativeDegreeError,
        "rank 1 < 2",
    ),
    (lambda: check_lambdas("55", 2), ArgumentTypeError, "got str '55'"),
    (lambda: check_lambdas([1, True], 2), ArgumentTypeError, "got bool"),
    (lambda: check_lambdas([1, "2"], 2), ArgumentTypeError, "real number"),
    (lambda: check_lambdas(None, 2), ArgumentTypeError, "NoneType"),
    (lambda: check_lambdas([1, np.nan], 2), DesignError, "finite and > 0"),
    (lambda: zd.zd_coefficients(5), DesignError, "one lambda per order"),
    (lambda: zd.zd_coefficients([1, 2, 3], degree=2), DesignError, "got 3 lambda"),
    (lambda: zd.zd_coefficients([]), DesignError, "at least one"),
    (lambda: zd.zd_coefficients(1e300, 4), DesignError, "beyond the double range"),
    (lambda: zd.zd_coefficients([1e200, 1e200]), DesignError, "c_2 of prod"),
    (
        lambda: zd.zd_controller(zd.plants.flexible_joint(), 1e300),
        DesignError,
        "beyond the double range",
    ),
    (lambda: require_siso(3, "a ZD design"), DesignError, "needs an AffineSystem"),
]


@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    CASES,
    ids=[f"{i}-{c[1].__name__}-{c[2][:25]}" for i, c in enumerate(CASES)],
)
def test_bad_input(call, error, fragment):
    assert issubclass(error, ZDControlError)
    with pytest.raises(error) as info:
        call()
    assert fragment in str(info.value)


def test_catalogue_size():
    assert len(CASES) >= 60


def test_numpy_integers_are_accepted():
    assert FJ.lie_f(np.int64(1)) == FJ.lie_f(1)
    assert zd.reference("sin(t)", np.int64(2)).output_labels[-1] == "yd[2]"
    assert check_lambdas(np.int64(5), np.int64(2)) == (5.0, 5.0)
    assert check_lambdas(np.array([1, 2]), 2) == (1.0, 2.0)
    assert zd.smooth_step(np.float64(2.0), order=np.int64(1)).output_labels == [
        "yd[0]",
        "yd[1]",
    ]
