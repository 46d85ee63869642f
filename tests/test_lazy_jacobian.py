"""The Jacobian of a fused loop is derived when a method first needs it.

Deriving ``dF/dx`` symbolically is the costliest part of generating a loop's
code, and explicit methods never call it. With the plain-Python backend it is
printed at the first call of ``jac``; numba (which compiles every kernel
against it) and loops whose derivatives have no code printer derive it at
once, as before. The expected values are those of the eager path: the
complete module, loaded as it was before the change.
"""

import pickle

import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.sim import loader
from zdcontrol.sim.codegen import jacobian_printable
from zdcontrol.sim.compiled import CompiledLoop
from zdcontrol.sim.fusion import Form

T = np.linspace(0, 2, 201)


@pytest.fixture(scope="module")
def loop():
    plant = zd.plants.flexible_joint()
    return zd.closed_loop(
        plant, zd.zd_controller(plant, 10), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )


def eager(compiled):
    """The same loop loaded from its complete source (Jacobian included)."""
    return loader.load(compiled.source, False)


def test_an_explicit_method_never_derives_the_jacobian(loop):
    compiled = CompiledLoop(loop, backend="python")
    assert compiled._jac is None
    x0, p = np.zeros(4), compiled.param_vector()
    U = compiled.input_array(T, 0)
    compiled.integrate(T, x0, p, U, method="RK45")
    assert compiled._jac is None
    assert "def jac(" not in compiled._base


def test_an_implicit_method_derives_it_and_gets_the_eager_numbers():
    # a loop of its own: loops of the same content share one loaded module
    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(plant, zd.zd_controller(plant, 7), zd.reference("sin(t)", 4))
    compiled = CompiledLoop(loop, backend="python")
    x0, p = np.array([0.3, 0.0, 0.1, 0.0]), compiled.param_vector()
    U = compiled.input_array(T, 0)
    fuse = compiled.fuse_time
    X, Y = compiled.integrate(T, x0, p, U, method="BDF")
    assert compiled._jac is not None and compiled.fuse_time > fuse
    # the eager module: the same generated code, loaded whole
    reference = CompiledLoop(loop, backend="python")
    reference._jacobian()
    X_ref, Y_ref = reference.integrate(T, x0, p, U, method="BDF")
    np.testing.assert_array_equal(X, X_ref)
    np.testing.assert_array_equal(Y, Y_ref)


def test_the_deferred_jac_is_the_eager_jac(loop):
    compiled = CompiledLoop(loop, backend="python")
    lazy = compiled.functions()
    whole = eager(compiled)
    assert lazy is not whole
    rng = np.random.default_rng(3)
    p = compiled.param_vector()
    U = compiled.input_array(T[:2], 0)
    for _ in range(3):
        x = rng.uniform(-1, 1, 4)
        J1, J2 = np.empty((4, 4)), np.empty((4, 4))
        assert lazy["jac"](0.4, x, p, T[:2], U, J1) == 0
        assert whole["jac"](0.4, x, p, T[:2], U, J2) == 0
        np.testing.assert_array_equal(J1, J2)
    # the Jacobian of x1' = x2 (the plant's first row): d/dx2 = 1, the rest 0
    np.testing.assert_array_equal(J1[0], [0.0, 1.0, 0.0, 0.0])


def test_a_pickled_loop_carries_source_text_with_the_jacobian(loop):
    compiled = CompiledLoop(loop, backend="python")
    copy = pickle.loads(pickle.dumps(compiled))
    assert copy._jac_form is None and "def jac(" in copy.source
    assert copy.source == compiled.source


def test_functions_without_printable_derivatives_derive_it_at_once():
    x = sp.Symbol("x", real=True)
    smooth = Form([x], [], [sp.sin(x) * x**3 + sp.Max(x, 0)], [x], [])
    assert jacobian_printable(smooth)
    assert not jacobian_printable(Form([x], [], [sp.sign(x) * x], [x], []))
    assert not jacobian_printable(Form([x], [], [sp.Abs(x)], [x], []))
    assert not jacobian_printable(Form([x], [], [sp.Function("f")(x)], [x], []))
