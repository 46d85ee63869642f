"""Sampled controllers: python-control's dt convention, the hold rules
against hand derivations, and the measured order of the tracking error."""

import math

import control as ct
import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.digital import sampled, simulate_sampled
from zdcontrol.exceptions import ArgumentError

PATH = "pi*sin(t)/4 + pi/4"


@pytest.fixture(scope="module")
def double_integrator():
    return zd.AffineSystem(["x1", "x2"], ["x2", 0], [0, 1], "x1")


def test_block_follows_python_controls_discrete_convention(fj_linear):
    block = sampled(zd.zgd_controller(fj_linear, 10, 1e-5), 2e-3)
    assert block.isdtime(strict=True) and block.dt == 2e-3
    assert block.input_labels == [
        "x1",
        "x2",
        "x3",
        "x4",
        "yd[0]",
        "yd[1]",
        "yd[2]",
        "yd[3]",
        "yd[4]",
    ]
    assert block.output_labels == ["u"] and block.state_labels == ["u"]


def test_zoh_holds_the_continuous_law_at_the_sample(fj_linear, rng):
    ctrl = zd.zd_controller(fj_linear, 10)
    block = sampled(ctrl, 1e-3)
    for _ in range(20):
        v = rng.normal(size=9)
        # python-control evaluates the continuous block's own law
        expected = float(np.asarray(ctrl.output(0.0, [], v))[0])
        u, _ = block.step(0.0, [], v)
        assert u == pytest.approx(expected, rel=1e-12)


def test_euler_hold_matches_the_hand_derivation(double_integrator):
    # x1' = x2, x2' = u, y = x1, lambdas (1, 1): u* = yd2 + 2 (yd1 - x2) + (yd0 - x1)
    # du*/dt along the held w: psi1 + 2 (yd2 - w) + (yd1 - x2), psi1 ~ yd2'.
    # w = u* + T/2 du*/dt  =>  w (1 + T) = u* + T/2 (psi1 + 2 yd2 + yd1 - x2)
    T = 0.01
    block = sampled(zd.zd_controller(double_integrator, 1), T, method="euler")
    x1, x2, yd0, yd1, yd2, yd2_prev = 0.3, -0.2, 0.5, 0.1, -0.4, -0.35
    state = np.array([yd2_prev, 1.0])
    w, nxt = block.step(0.0, state, [x1, x2, yd0, yd1, yd2])
    ustar = yd2 + 2 * (yd1 - x2) + (yd0 - x1)
    psi1 = (yd2 - yd2_prev) / T
    assert w == pytest.approx(
        (ustar + T / 2 * (psi1 + 2 * yd2 + yd1 - x2)) / (1 + T), rel=1e-13
    )
    assert list(nxt) == [yd2, 1.0]


def test_taylor_hold_matches_the_hand_derivation(double_integrator):
    # d2u*/dt2 = psi2 + 2 psi1 + (yd2 - w_prev): the second derivative of u*
    # along (x2, w) with w held (w' = 0), yd2' = psi1, psi1' = psi2; the
    # first-moment term -(T/12) (D1 - D1_prev) with D1 = D1_0 - 2 w.
    T = 0.01
    block = sampled(zd.zd_controller(double_integrator, 1), T, method="taylor")
    x1, x2, yd0, yd1, yd2 = 0.3, -0.2, 0.5, 0.1, -0.4
    h1, h2, w_prev, d1_prev = -0.35, -0.31, 0.7, 0.25
    w, nxt = block.step(0.0, [h1, h2, w_prev, d1_prev, 2.0], [x1, x2, yd0, yd1, yd2])
    ustar = yd2 + 2 * (yd1 - x2) + (yd0 - x1)
    psi1 = (3 * yd2 - 4 * h1 + h2) / (2 * T)
    psi2 = (yd2 - 2 * h1 + h2) / T**2
    d1_0 = psi1 + 2 * yd2 + yd1 - x2
    d2 = psi2 + 2 * psi1 + (yd2 - w_prev)
    # w = u* + T/2 (d1_0 - 2w) + T^2/6 d2 - T/12 (d1_0 - 2w - d1_prev)
    expected = (ustar + T / 2 * d1_0 + T**2 / 6 * d2 - T / 12 * (d1_0 - d1_prev)) / (
        1 + T - T / 6
    )
    assert w == pytest.approx(expected, rel=1e-13)
    assert list(nxt) == pytest.approx([yd2, h1, expected, d1_0 - 2 * expected, 2.0])


def test_zgd_state_is_integrated_exactly_for_frozen_coefficients(fj_linear):
    eta, T = 1e-5, 1e-3
    block = sampled(zd.zgd_controller(fj_linear, 10, eta), T)
    a = 1.61 * 0.00767 * 70.0 / (2.6 * 0.0021 * 0.0059)  # K_s K_m K_g/(R_m J_h J_l)
    v = np.array([0.1, 0.0, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.0])
    ustar = float(np.asarray(zd.zd_controller(fj_linear, 10).output(0.0, [], v))[0])
    u0 = 0.3
    # du/dt = -eta a^2 (u - u*): exact solution over T with the inputs frozen
    expected = ustar + (u0 - ustar) * math.exp(-eta * a**2 * T)
    held, nxt = block.step(0.0, [u0], v)
    assert held == u0
    assert nxt[0] == pytest.approx(expected, rel=1e-10)
    euler = sampled(zd.zgd_controller(fj_linear, 10, eta), T, method="euler")
    assert euler.step(0.0, [u0], v)[1][0] == pytest.approx(
        u0 - T * eta * a**2 * (u0 - ustar), rel=1e-10
    )


def test_taylor_is_refused_for_a_dynamic_law(fj_linear):
    with pytest.raises(ArgumentError, match="static"):
        sampled(zd.zgd_controller(fj_linear, 10, 1e-5), 1e-3, method="taylor")


def _steady_error(plant, method, T):
    horizon = 5.0
    tp = np.arange(0.0, horizon + T / 2, T)
    resp = simulate_sampled(
        plant, zd.zd_controller(plant, 10), zd.reference(PATH, 4), T, tp, method=method
    )
    return float(np.max(np.abs(resp.outputs[2][tp >= 3.5])))


@pytest.mark.parametrize("method", ["zoh", "euler", "taylor"])
def test_order_of_the_steady_state_error(fj_linear, method):
    """Figure-3 scenario (y1, lambda = 10, pi sin(t)/4 + pi/4, x(0) = 0).

    The derivation in zdcontrol.digital.sampled predicts O(T), O(T^2) and
    O(T^3); docs/digital.md has the full sweep 1e-2 .. 1e-4 s.
    """
    Ts = [4e-3, 2e-3]
    errors = [_steady_error(fj_linear, method, T) for T in Ts]
    slope = math.log(errors[0] / errors[1]) / math.log(Ts[0] / Ts[1])
    expected = {"zoh": 1.0, "euler": 2.0, "taylor": 3.0}[method]
    assert slope == pytest.approx(expected, abs=0.25), (errors, slope)


def test_python_control_runs_the_block_as_a_discrete_system(fj_linear, rng):
    block = sampled(zd.zd_controller(fj_linear, 10), 1e-2, method="taylor")
    n = 12
    timepts = 1e-2 * np.arange(n)
    U = rng.normal(size=(9, n))
    resp = ct.input_output_response(block, timepts, U, block.initial_vector())
    state, held = block.initial_vector(), []
    for k in range(n):
        u, state = block.step(timepts[k], state, U[:, k])
        held.append(u)
    assert np.allclose(resp.outputs, held, rtol=1e-13, atol=0)
