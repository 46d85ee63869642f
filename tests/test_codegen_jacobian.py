"""The generated code against sympy's own evaluation, entry by entry.

:func:`zdcontrol.sim.codegen.jacobian` differentiates through the common
subexpressions of the dynamics (the chain rule, forward); the reference here
is ``sympy.Matrix.jacobian`` of the expanded dynamics, evaluated by sympy at
the same points. The right-hand side's step functions (printed without
sympy's rewrite) are checked against sympy's values, on the step too.
"""

import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.sim.codegen import generate, jacobian
from zdcontrol.sim.fusion import Form, Symbols, form_of


def _generated_jac(form, params):
    namespace: dict = {}
    exec(generate(form, params) + jacobian(form, params), namespace)
    return namespace["jac"]


def _sympy_jac(form, point):
    direct = sp.Matrix(form.dynamics).jacobian(form.states)
    direct = direct.replace(sp.DiracDelta, lambda *_: sp.S.Zero)
    return np.array(direct.xreplace(point).evalf(), dtype=float)


def _check(form, params, points, inputs=()):
    jac = _generated_jac(form, params)
    n = len(form.states)
    T = np.array([0.0, 10.0])
    U = np.array([[v, v] for v in inputs], dtype=float).reshape(len(inputs), 2)
    for x, p in points:
        point = dict(zip(form.states, x, strict=True))
        point |= dict(zip(params, p, strict=True))
        point |= dict(zip(form.inputs, inputs, strict=True))
        out = np.full((n, n), np.nan)
        assert jac(0.3, np.array(x), np.array(p), T, U, out) == 0
        expected = _sympy_jac(form, point)
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(out, expected, rtol=0, atol=1e-12 * scale)


def test_shared_and_non_smooth_subexpressions_differentiate_like_sympy():
    x0, x1, x2, p0, u0 = sp.symbols("_x0 _x1 _x2 _p0 _u0", real=True)
    inner = sp.sin(x0 * x2)
    dynamics = [
        x1 * inner + p0 * u0 * x0,
        sp.exp(-x0 * x2) * inner**2 / (1 + x1**2) + sp.Max(x0, x2),
        sp.Heaviside(x1) * x0**3
        + sp.Piecewise((x2**2, x0 > 0), (x2, True))
        + sp.tanh(inner + x1)
        + sp.sign(x2) * p0
        + sp.sign(inner + x2) * sp.Abs(inner + x2) ** 0.6,
    ]
    form = Form([x0, x1, x2], [u0], dynamics, [x0], [])
    rng = np.random.default_rng(7)
    points = [(rng.uniform(-2, 2, 3), rng.uniform(0.5, 2, 1)) for _ in range(20)]
    _check(form, [p0], points, inputs=(0.4,))


def test_a_fused_closed_loop_differentiates_like_sympy():
    plant = zd.plants.flexible_joint()
    ctrl = zd.zd_controller(plant, [2.0, 3.0, 4.0, 5.0])
    loop = zd.closed_loop(plant, ctrl, zd.reference("sin(t)", 4))
    syms = Symbols()
    form = form_of(loop, syms)
    params = list(syms.params.values())
    defaults = [syms.defaults[name] for name in syms.params]
    rng = np.random.default_rng(3)
    n = len(form.states)
    points = [(rng.uniform(-1, 1, n), defaults) for _ in range(10)]
    _check(form, params, points)


@pytest.mark.parametrize("power", [2, 9])
def test_a_state_that_enters_only_through_a_power(power):
    x0, x1 = sp.symbols("_x0 _x1", real=True)
    form = Form([x0, x1], [], [x1, -(x0**power) - x1 * (x0**2 + x1**2)], [x0], [])
    points = [((0.7, -0.3), ()), ((-1.2, 0.5), ())]
    _check(form, [], points)


@pytest.mark.parametrize("h0", [sp.S.Half, sp.S.Zero, sp.S.One])
def test_step_functions_print_their_values(h0):
    x0, x1 = sp.symbols("_x0 _x1", real=True)
    dynamics = [
        sp.Heaviside(x0 - 1, h0) + 2 * sp.Heaviside(3 * x1 - x0, h0),
        sp.Heaviside(sp.Min(1.5, x0 + x1) - 1, h0) * x1,
    ]
    form = Form([x0, x1], [], dynamics, [x0], [])
    namespace: dict = {}
    exec(generate(form, []), namespace)
    T, U = np.array([0.0, 1.0]), np.zeros((0, 2))
    # on both sides of each step, and on it (0.5 and 1.5 make x0 + x1 = 2)
    for x in [(0.3, 0.9), (1.0, 1 / 3), (2.0, -1.0), (1.0, 0.0), (0.5, 1.5)]:
        out = np.full(2, np.nan)
        assert namespace["rhs"](0.0, np.array(x), np.zeros(0), T, U, out) == 0
        point = dict(zip(form.states, x, strict=True))
        expected = [float(e.xreplace(point)) for e in dynamics]
        np.testing.assert_array_equal(out, expected)
