"""Names that reach generated Python, Unicode forms of names, constants out of range.

- Names the code printers use themselves (``e``, ``arcsin``, ``select``,
  ``ceil``...), taken from the printers' own output, work as parameter names
  on every backend and give the closed-form solution.
- Two names that Python's parser reads as one (NFKC: ``ℓ``/``l``,
  ``ｘ``/``x``) are refused wherever names are declared.
- Constants beyond double precision are refused at construction, naming the
  constant.
"""

import functools
import inspect
import keyword
import math
import re
import warnings

import numpy as np
import pytest
import sympy as sp
from test_bad_inputs_symbolic import model

import zdcontrol as zd
from zdcontrol import ExpressionError, ModelError, ZDControlError
from zdcontrol.symbolic.lie import is_zero, lie_derivative
from zdcontrol.symbolic.names import check_name, normal_form
from zdcontrol.symbolic.parsing import RESERVED_NAMES, parse_expression

#: Terms that vanish on x1 = 0 (or add up to zero there) and make every
#: printer print its own function names: arcsin, ceil, select, minimum...
VANISHING = (
    "asin(x1) + Min(x1, 1) + Max(x1, -1) + sign(x1) + Abs(x1) + Heaviside(x1 - 1)"
    " + atan2(x1, 1) + log(1 + x1**2) + sqrt(1 + x1**2) - 1 + tanh(x1)"
    " + acos(x1) - pi/2 + atan(x1) + sinh(x1) + cosh(x1) - 1 + exp(x1) - 1"
)
#: Terms the fused backends cannot differentiate (the python-control backend
#: only): floor and ceiling.
STEPS = " + floor(x1) + ceiling(x1)"


def _printer_names() -> list[str]:
    """Every identifier the numpy, math and mpmath printers put in their code."""
    x1, x2, k = sp.symbols("x1 x2 k", real=True)
    table = {"x1": x1, "x2": x2, "k": k}
    expr = parse_expression(f"-k*x2 + E + {VANISHING}{STEPS}", table)
    found = set()
    for modules in ("numpy", "math", "mpmath"):
        source = inspect.getsource(sp.lambdify([x1, x2, k], expr, modules))
        found |= set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", source))
    found -= {"x1", "x2", "k", "_lambdifygenerated", "return", "def"}
    names = sorted(
        n
        for n in found
        if not keyword.iskeyword(n) and n not in RESERVED_NAMES and n[0] != "_"
    )
    extra = ["numpy", "np", "math", "mpmath", "builtins", "inf", "where", "arctan2"]
    return [*names, *extra, "heaviside", "amin", "float", "range", "x0", "cse0"]


SHADOWING = _printer_names()


def test_the_catalogue_holds_the_reported_names():
    assert {"e", "arcsin", "ceil", "select", "minimum", "maximum"} <= set(SHADOWING)
    assert len(SHADOWING) >= 20


#: The two states get printer names too: ``e`` (Euler's number to numpy,
#: math and mpmath) and ``arcsin`` (numpy's function).
STATES = ("e", "arcsin")
PARAMS = tuple(n for n in SHADOWING if n not in STATES)


@functools.cache
def _plant(steps: bool):
    # e = 0 for all t, so d(arcsin)/dt = -K arcsin + E with K the mean of the
    # parameters (all 2): arcsin(t) = E/2 (1 - exp(-2 t))
    terms = VANISHING + (STEPS if steps else "")
    mean = f"({' + '.join(PARAMS)})/{len(PARAMS)}"
    rhs = f"-{mean}*arcsin + E + {terms.replace('x1', 'e')}"
    return zd.AffineSystem(
        list(STATES), ["-e", rhs], [0, 0], "arcsin", params=dict.fromkeys(PARAMS, 2.0)
    ).to_iosys()


T = np.linspace(0.0, 1.0, 11)
CLOSED_FORM = math.e / 2.0 * (1.0 - np.exp(-2.0 * T))


# numba compiles the very source the python backend runs (one printer), and
# compiling this kitchen sink takes half a minute: numba runs the ZD loop below
@pytest.mark.parametrize("backend", ["control", "python"])
def test_printer_names_as_states_and_parameters_on_every_backend(backend):
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.FallbackWarning)
        resp = zd.simulate(_plant(False), T, 0, [0.0, 0.0], backend=backend)
    np.testing.assert_allclose(resp.outputs[0], CLOSED_FORM, rtol=1e-6, atol=1e-9)


def test_printer_names_with_floor_and_ceiling_on_the_control_backend():
    # the fused backends cannot differentiate floor/ceiling: control only
    resp = zd.simulate(_plant(True), T, 0, [0.0, 0.0], backend="control")
    np.testing.assert_allclose(resp.outputs[0], CLOSED_FORM, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("name", ["e", "mpf", "pi_", "x0"])
def test_a_verdict_does_not_depend_on_the_state_name(name):
    # L_G L_f h = s - E vanishes at s = E only: Case II, whatever s is called
    plant = zd.AffineSystem([name, "x2"], ["x2", "0"], [0, f"{name} - E"], name)
    statement = plant.relative_degree().statement
    assert statement == f"L_G L_f^1 h = {name} - E vanishes on [Eq({name}, E)]: Case II"
    assert is_zero(sp.Symbol(name, real=True) - sp.E) is False


def test_controller_law_with_a_parameter_named_e_matches_every_backend():
    # the ZD error obeys e'' + 2 lam e' + lam^2 e = 0 whatever the plant's names
    plant = zd.AffineSystem(
        ["x1", "x2"], ["x2", "-e*sin(x1) + E*x2/10"], [0, 1], "x1", params={"e": 2.0}
    )
    loop = zd.closed_loop(plant, zd.zd_controller(plant, 3.0), zd.reference("0", 2))
    t = np.linspace(0.0, 2.0, 21)
    closed = 0.5 * (1.0 + 3.0 * t) * np.exp(-3.0 * t)  # e(0) = 0.5, e'(0) = 0
    for backend in ("control", "python", "numba"):
        resp = zd.simulate(loop, t, initial_state=[0.5, 0.0], backend=backend)
        np.testing.assert_allclose(resp.outputs[0], closed, atol=1e-6)


# -- Unicode forms of names -----------------------------------------------------


XI = sp.Symbol("ｘ1", real=True)
DESIGN = zd.zd_design(zd.plants.flexible_joint(), 10, order=5)

NFKC_CASES = [
    ("param-ell-l", model(params={"l": 1.0, "ℓ": 2.0}), "'l' and 'ℓ' are one name"),
    (
        "state-param",
        model(f=["x2", "-l*x1"], params={"l": 1.0, "ｘ1": 2.0}),
        "one name",
    ),
    ("fullwidth-state", model(states=["x1", "ｘ1"]), "'x1' and 'ｘ1' are one name"),
    (
        "symbol-pair",
        model(params={sp.Symbol("µ"): 1.0, sp.Symbol("μ"): 2.0}),
        "one name",
    ),
    (
        "from-dynamics",
        lambda: zd.AffineSystem.from_dynamics(["x1", "ｕ"], ["u", "0"], ["u"], "x1"),
        "'ｕ' and 'u' are one name",
    ),
    ("keyword", model(states=["x1", "ｉｆ"]), "(which Python reads as 'if')"),
    ("time", model(params={"ｔ": 1.0}), "(which Python reads as 't') is reserved"),
    ("function", model(params={"ｓｉｎ": 1.0}), "reads as 'sin') is reserved"),
    ("underscore", model(params={"＿k": 1.0}), "starts with '_'"),
    (
        "lie-derivative",
        lambda: lie_derivative("ℓ*l", ["0", "1"], ["ℓ", "l"]),
        "'ℓ' and 'l' are one name",
    ),
    (
        "parser-table",
        lambda: parse_expression("x", {"ℓ": sp.Symbol("a"), "l": sp.Symbol("b")}),
        "one name to Python's parser",
    ),
    (
        "controller-state",
        lambda: zd.controller_block(
            DESIGN,
            -(DESIGN.J + DESIGN.integral_terms([XI])) / DESIGN.decoupling,
            states=[XI],
            dynamics=[DESIGN.error],
        ),
        "clash with the plant's states",
    ),
    (
        "controller-states-pair",
        lambda: zd.controller_block(
            DESIGN,
            DESIGN.J,
            states=[sp.Symbol("ℓ", real=True), sp.Symbol("l", real=True)],
            dynamics=[0, 0],
        ),
        "'ℓ' and 'l' are one name",
    ),
]


@pytest.mark.parametrize(
    "call, fragment", [c[1:] for c in NFKC_CASES], ids=[c[0] for c in NFKC_CASES]
)
def test_names_that_normalise_alike(call, fragment):
    with pytest.raises(ModelError) as info:
        call()
    assert isinstance(info.value, ZDControlError)
    assert fragment in str(info.value)


@pytest.mark.parametrize("spelling", ["ℓ", "l"])
def test_a_declared_name_is_reached_in_the_form_python_reads(spelling):
    # ℓ is declared; a string may write it as ℓ or l, as Python reads both as l
    plant = zd.AffineSystem(
        ["x1", "x2"], ["x2", f"-{spelling}*x1"], [0, 1], "x1", params={"ℓ": 3.0}
    )
    (ell,) = plant.params
    assert ell.name == "ℓ" and plant.state_names == ["x1", "x2"]
    assert plant.f[1] == -ell * plant.states[0]
    assert plant.numeric("ℓ + l") == 6.0


def test_normal_form_is_pythons():
    for name in ("ℓ", "ｘ1", "µ", "ﬁ", "Ⅸ", "θ"):
        namespace: dict = {}
        exec(f"{name} = 1", namespace)  # what Python itself binds
        (bound,) = (k for k in namespace if k != "__builtins__")
        assert normal_form(name) == bound
    assert check_name("θ", "a state") == "θ"


# -- constants beyond double precision -------------------------------------------

X = sp.Symbol("x", real=True)

RANGE_CASES = [
    ("float-product", "z*1e308*10", "1.00e+309"),
    ("integer-product", "10**99*10**99*10**99*10**99*10**10*z", "1.00e+406"),
    ("tiny-divisor", "z/(1e-300*1e-300)", "1.00e+600"),
    ("tiny-product", "z*1e-300*1e-300", "1.00e-600"),
    ("exp", "exp(800)*z", "exp(800) = 2.73e+347"),
    ("inside-a-function", "sin(exp(800))*z", "exp(800) = 2.73e+347"),
    ("coefficient", "1e308*pi*z", "1.0e+308*pi = 3.14e+308"),
    ("negative", "-1e308*10 + z", "-1.00e+309"),
]


@pytest.mark.parametrize(
    "text, constant", [c[1:] for c in RANGE_CASES], ids=[c[0] for c in RANGE_CASES]
)
def test_constants_beyond_double_range_in_strings(text, constant):
    for call in (
        lambda: parse_expression(text, {"z": X}),
        model(f=["x2", text.replace("z", "x1")]),
        lambda: zd.reference(text.replace("z", "sin(t)"), 2),
    ):
        with pytest.raises(ExpressionError) as info:
            call()
        message = str(info.value)
        assert f"the constant {constant}" in message
        assert "double-precision" in message and "rescale" in message


@pytest.mark.parametrize(
    "expr",
    [
        sp.Integer(10) ** 400 * X,
        sp.Float("1e-400") * X,
        sp.Rational(10**400, 3) + X,
        sp.Piecewise((sp.Float("1e400") * X, X > 0), (X, True)),
        sp.exp(1000, evaluate=False) * X,
    ],
)
def test_constants_beyond_double_range_in_sympy(expr):
    with pytest.raises(ExpressionError, match="double-precision"):
        zd.AffineSystem([X, "x2"], ["x2", expr], [0, 1], X)


@pytest.mark.parametrize(
    "text", ["1e-310*x", "1e308*x + 1e300*pi*x", "exp(700)*x", "x/1e-300", "2.0**100*x"]
)
def test_constants_inside_double_range_are_kept(text):
    expr = parse_expression(text, {"x": X})
    f = sp.lambdify(X, expr, "math")
    assert math.isfinite(f(1e-3))


@pytest.mark.parametrize("value", [10**400, sp.Rational(10**400, 3)])
def test_parameter_values_beyond_double_range(value):
    with pytest.raises(ModelError, match=r"must be finite in double precision"):
        model(params={"k": value})()
    with pytest.raises(zd.ArgumentError, match="beyond the range of double"):
        zd.plants.flexible_joint().with_params(K_s=10**400)


# -- symbol names that are not identifiers, in blocks built from sympy ----------

#: Symbol names a SymbolicIOSystem may be given (sympy accepts any string):
#: none of them may reach generated Python as code.
PYTHON_PAYLOADS = [
    "__import__('os').system('touch PWNED')",
    "x):\n    open('PWNED', 'w')\n#",
    "x\nimport os",
    "lambda",
    "None",
    "True",
    "print",
    "__builtins__",
    "_Dummy_1",
    "x0",
    "e",
    "ℓ",
]


@pytest.mark.parametrize("name", PYTHON_PAYLOADS)
@pytest.mark.parametrize("backend", ["control", "python"])
def test_symbol_names_never_become_code(name, backend, tmp_path, monkeypatch):
    # dx/dt = -a x + E with x(0) = 0: x = E/a (1 - exp(-a t)); the state and
    # the parameter carry the payload names
    monkeypatch.chdir(tmp_path)
    x, a = sp.Symbol(name, real=True), sp.Symbol(name + "_a", real=True)
    lag = zd.SymbolicIOSystem(
        states=[x],
        inputs=[],
        dynamics=[-a * x + sp.E],
        outputs=[x],
        params={a: 2.0},
        state_names=["x"],
        output_names=["y"],
        name="lag",
    )
    resp = zd.simulate(lag, T, 0, [0.0], backend=backend)
    np.testing.assert_allclose(resp.outputs[0], CLOSED_FORM, rtol=1e-6, atol=1e-9)
    assert list(tmp_path.iterdir()) == []
