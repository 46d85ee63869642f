"""Conformance of every integrator: the same ODEs with closed forms, every method.

Each ODE is a one-block loop run by ``zd.simulate`` on every method (scipy's
through the driver or ODEPACK, the batch kernels), on the fused Python
backend and, for scipy's methods, on python-control's; the expected values
are closed forms derived by hand and scipy's ``solve_ivp`` (DOP853 at a
tighter tolerance, events for the crossing):

- linear: x1' = x2, x2' = -4 x1 - 0.4 x2 from (1, 0), x(t) = expm(A t) x0;
- stiff-ish: x' = -50 (x - cos t) from 0, x = (2500 cos t + 50 sin t
  - 2500 e^{-50 t}) / 2501;
- finite-time escape: x' = x^2 from 1, x = 1/(1 - t), no solution at t = 1;
- an event at the divergence bound: x' = x from 1 crosses 100 at ln 100.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import sympy as sp
from scipy.integrate import solve_ivp

import zdcontrol as zd
from zdcontrol.sim.options import METHODS, SCIPY_METHODS
from zdcontrol.symbolic.iosys import TIME

RTOL, ATOL = 1e-9, 1e-11
CASES = [("python", m) for m in METHODS] + [("control", m) for m in SCIPY_METHODS]


def block(dynamics, states, name):
    """A loop of one block: ``x' = dynamics``, outputs the states."""
    xs = sp.symbols(states, real=True)
    xs = xs if isinstance(xs, tuple) else (xs,)
    return zd.SymbolicIOSystem(
        states=xs,
        inputs=[],
        dynamics=dynamics(*xs),
        outputs=list(xs),
        output_names=[f"y{i}" for i in range(len(xs))],
        name=name,
    )


LINEAR = block(lambda a, b: [b, -4 * a - 0.4 * b], "a b", "linear")
STIFF = block(lambda x: [-50 * (x - sp.cos(TIME))], "x", "stiff")
ESCAPE = block(lambda x: [x**2], "x", "escape")
GROWTH = block(lambda x: [x], "x", "growth")


def run(loop, T, x0, backend, method, **kw):
    return zd.simulate(
        loop,
        T,
        X0=x0,
        backend=backend,
        method=method,
        rtol=RTOL,
        atol=ATOL,
        on_failure="return",
        **kw,
    )


def scipy_reference(f, T, x0, **kw):
    return solve_ivp(f, (T[0], T[-1]), x0, t_eval=T, rtol=1e-12, atol=1e-14, **kw)


@pytest.mark.parametrize(("backend", "method"), CASES)
def test_linear(backend, method):
    T = np.linspace(0, 5, 51)
    resp = run(LINEAR, T, [1.0, 0.0], backend, method)
    assert resp.outcome.status == "ok"
    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    exact = np.array([scipy.linalg.expm(A * t) @ [1.0, 0.0] for t in T]).T
    np.testing.assert_allclose(resp.states, exact, atol=1e-6)
    ref = scipy_reference(lambda t, x: A @ x, T, [1.0, 0.0], method="DOP853")
    np.testing.assert_allclose(resp.states, ref.y, atol=1e-6)


@pytest.mark.parametrize(("backend", "method"), CASES)
def test_stiffish(backend, method):
    T = np.linspace(0, 2, 41)
    resp = run(STIFF, T, [0.0], backend, method)
    assert resp.outcome.status == "ok"
    exact = (2500 * np.cos(T) + 50 * np.sin(T) - 2500 * np.exp(-50 * T)) / 2501
    np.testing.assert_allclose(resp.states[0], exact, atol=1e-6)
    ref = scipy_reference(lambda t, x: -50 * (x - np.cos(t)), T, [0.0], method="Radau")
    np.testing.assert_allclose(resp.states[0], ref.y[0], atol=1e-6)


@pytest.mark.parametrize(("backend", "method"), CASES)
def test_finite_time_escape(backend, method):
    T = np.linspace(0, 2, 21)
    # the step limit ends the creep towards the pole that some solvers make
    # (each step closer, never across)
    resp = run(ESCAPE, T, [1.0], backend, method, max_steps=20_000)
    # x = 1/(1 - t): the run stops just before t = 1, with a huge x there; a
    # state that grew without bound is a divergence (no method would help),
    # never a solver failure that advises another method
    assert resp.outcome.status == "diverged"
    error = resp.outcome.error
    assert isinstance(error, zd.DivergenceError)
    assert "grew without bound" in str(error) and "method=" not in str(error)
    assert 0.99 < error.t <= 1.0 + 1e-6
    assert error.x[0] > 1e3 or not math.isfinite(error.x[0])
    assert resp.time[-1] < error.t
    early = resp.time < 0.95
    assert early.sum() == 10
    np.testing.assert_allclose(
        resp.states[0][early], 1 / (1 - resp.time[early]), rtol=1e-5
    )


@pytest.mark.parametrize(("backend", "method"), CASES)
def test_event_at_the_divergence_bound(backend, method):
    T = np.linspace(0, 10, 101)
    resp = run(GROWTH, T, [1.0], backend, method, divergence_bound=100.0)
    assert resp.outcome.status == "diverged"
    error = resp.outcome.error
    assert isinstance(error, zd.DivergenceError)

    def crossing(t, x):
        return 100.0 - abs(x[0])

    crossing.terminal = True
    ref = solve_ivp(lambda t, x: x, (0, 10), [1.0], events=crossing, rtol=1e-12)
    assert error.t == pytest.approx(ref.t_events[0][0], abs=1e-6)
    assert error.t == pytest.approx(math.log(100.0), abs=1e-6)
    np.testing.assert_allclose(error.x, [100.0], rtol=1e-6)
    # the samples before the crossing, and only those
    assert resp.time[-1] == pytest.approx(4.6)
    np.testing.assert_allclose(resp.states[0], np.exp(resp.time), rtol=1e-7)


@pytest.mark.parametrize(("backend", "method"), CASES)
def test_min_step_is_honoured_by_every_method(backend, method):
    # x' = x^2 from 1 needs ever smaller steps towards t = 1; with min_step =
    # 1e-2 every method stops where its step would fall below that, long
    # before the steps the free run takes there (the free runs go on to
    # 0.99 < t <= 1, see test_finite_time_escape)
    T = np.linspace(0, 2, 21)
    resp = run(ESCAPE, T, [1.0], backend, method, solver_kwargs={"min_step": 1e-2})
    assert resp.outcome.status != "ok"
    assert resp.outcome.t_stop < 0.995
    np.testing.assert_allclose(resp.states[0], 1 / (1 - resp.time), rtol=1e-5)
