"""The constant-gain extended Kalman observer, sampled and continuous."""

import math

import control as ct
import numpy as np
import pytest
from conftest import hand_rhs
from scipy.integrate import solve_ivp

import zdcontrol as zd
from zdcontrol.digital import extended_observer, simulate_sampled


def test_gains_make_the_error_dynamics_stable(fj_linear):
    # the linearization typed from eq. (17) at the origin, by hand
    p = {
        "K_s": 1.61,
        "J_h": 0.0021,
        "J_l": 0.0059,
        "K_m": 0.00767,
        "K_g": 70.0,
        "R_m": 2.6,
        "m": 0.403,
        "g": -9.81,
        "h": 0.06,
    }
    kb = p["K_m"] ** 2 * p["K_g"] ** 2 / (p["R_m"] * p["J_h"])
    mgh = p["m"] * p["g"] * p["h"] / p["J_l"]
    A = np.array(
        [
            [0, 1, 0, 0],
            [0, -kb, p["K_s"] / p["J_h"], 0],
            [0, 0, 0, 1],
            [mgh, kb, -p["K_s"] / p["J_h"] - p["K_s"] / p["J_l"] + mgh, 0],
        ]
    )
    C = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    cont = extended_observer(fj_linear)
    assert np.max(np.linalg.eigvals(A - cont.gain @ C).real) < 0
    T = 1e-3
    samp = extended_observer(fj_linear, dt=T)
    Ad = ct.c2d(ct.ss(A, np.zeros((4, 1)), C, 0), T).A
    # correct-then-predict error: e+ = Ad (I - L C) e
    radius = np.max(np.abs(np.linalg.eigvals(Ad @ (np.eye(4) - samp.gain @ C))))
    assert radius < 1


def _open_loop(T, n, p):
    """Plant under a known piecewise-constant input, by hand (scipy)."""
    x = np.array([0.2, 0.0, -0.05, 0.0])
    xs, us = [x], []
    for k in range(n):
        u = 0.5 * math.sin(3 * k * T)
        sol = solve_ivp(
            lambda _t, z, u=u: hand_rhs(z, u, p),
            (0, T),
            x,
            rtol=1e-12,
            atol=1e-14,
            method="DOP853",
        )
        x = sol.y[:, -1]
        xs.append(x)
        us.append(u)
    return np.array(xs), np.array(us)


def test_sampled_observer_recovers_the_rates(fj_linear, table1):
    T, n = 1e-3, 600
    xs, us = _open_loop(T, n, table1)
    obs = extended_observer(fj_linear, dt=T)
    prior = obs.initial_estimate(xs[0][[0, 2]])
    for k in range(n):
        est = obs.correct(prior, xs[k][[0, 2]])
        prior = obs.predict(est, us[k])
    err = np.abs(est - xs[n - 1])
    assert err[1] < 1e-6 and err[3] < 1e-6, err  # rates, from angles only


def test_continuous_observer_in_an_interconnect(fj_linear):
    obs = extended_observer(fj_linear)
    plant = fj_linear.to_iosys()
    sys = ct.interconnect(
        [plant, obs],
        connections=[["observer.x1", "plant.x1"], ["observer.x3", "plant.x3"]],
        inplist=[["plant.u", "observer.u"]],
        outlist=["plant.x2", "observer.xhat[1]", "plant.x4", "observer.xhat[3]"],
        inputs=["u"],
        check_unused=False,
    )
    tp = np.linspace(0, 1.0, 51)
    x0 = np.concatenate([[0.2, 0.5, -0.05, 0.0], np.zeros(4)])
    resp = ct.input_output_response(
        sys, tp, np.sin(3 * tp), x0, solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11}
    )
    y = resp.outputs
    assert abs(y[0, -1] - y[1, -1]) < 1e-5 and abs(y[2, -1] - y[3, -1]) < 1e-5


def test_angles_only_loop_tracks_like_full_state_without_quantization(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    T = 1e-3
    tp = np.arange(0, 1.5 + T / 2, T)
    obs = extended_observer(fj_linear, dt=T)
    full = simulate_sampled(fj_linear, ctrl, ref, T, tp)
    angles = simulate_sampled(fj_linear, ctrl, ref, T, tp, observer=obs)
    assert angles.output_labels[-4:] == [f"xhat[{i}]" for i in range(4)]
    late = tp > 1.0
    gap = np.max(np.abs(angles.outputs[2][late] - full.outputs[2][late]))
    assert gap < 1e-3 * np.max(np.abs(full.outputs[2][late]))


def test_quantized_noisy_loop_error_is_at_the_encoder_resolution(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    T, counts, sigma = 1e-3, 4096, 1e-4
    q = 2 * math.pi / counts
    obs = extended_observer(
        fj_linear, dt=T, measurement_noise=math.hypot(q / 12**0.5, sigma)
    )
    tp = np.arange(0, 2.0 + T / 2, T)
    start = {"x1": math.pi / 4, "x2": math.pi / 4}  # on the path: y, y' = yd, yd'
    resp = simulate_sampled(
        fj_linear,
        ctrl,
        ref,
        T,
        tp,
        method="taylor",
        observer=obs,
        quantization=counts,
        noise=sigma,
        seed=1,
        initial_state=start,
    )
    e = resp.outputs[2][tp > 1.5]
    # y = x1 + x3 is read through two encoders: a few counts, not more
    assert np.max(np.abs(e)) < 4 * q
    assert np.sqrt(np.mean(e**2)) > q / 20  # and the encoder does show


def test_observer_of_another_plant_is_refused(fj_linear):
    other = zd.AffineSystem(["z1", "z2"], ["z2", 0], [0, 1], "z1")
    with pytest.raises(zd.ArgumentError, match="estimates the states"):
        simulate_sampled(
            fj_linear,
            zd.zd_controller(fj_linear, 10),
            zd.reference("sin(t)", 4),
            1e-3,
            [0, 0.01],
            observer=extended_observer(other, dt=1e-3),
        )
