"""The tracking error of an angle read modulo 2 pi: wrapped, in every law and signal.

A continuous joint's angle is read with ``atan2`` (in ``[-pi, pi]``); a path
through ``+-pi`` makes the plain difference ``y - yd`` jump by ``2 pi`` and a
ZD law then turns the joint the long way round. The model's
``output_error`` wraps the difference instead. Expected values are the error
ODE's closed forms (double pole ``lam``: ``e = (e0 + (de0 + lam e0) t)
exp(-lam t)``; with one integral, triple pole, derived below), which hold
through the crossing only if no ``2 pi`` jump enters.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import sympy as sp
from robot_urdfs import (
    YPR_OFFSETS,
    YPR_Q0,
    YPR_RATES,
    YPR_V0,
    write,
    yaw_pitch_roll,
)

import zdcontrol as zd

LAM = 8.0
Q0, V0, OFFSETS, RATES = YPR_Q0, YPR_V0, YPR_OFFSETS, YPR_RATES
T = np.linspace(0.0, 0.6, 25)
SHORT = np.linspace(0.0, 0.3, 13)  # both crossings (0.06 s, 0.12 s) inside


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    path = write(tmp_path_factory.mktemp("urdf"), "ypr", yaw_pitch_roll())
    return zd.plants.from_urdf(path)


def _reference(orders: int = 2):
    start = Q0 - OFFSETS
    paths = [f"{q:.17g} + ({w:.17g})*t" for q, w in zip(start, RATES, strict=True)]
    return zd.reference(paths, orders)


def _run(loop, model, backend="auto", rtol=1e-11, atol=1e-12, times=T):
    extra = np.zeros(loop.nstates - model.nstates)
    x0 = np.concatenate([model.state(Q0, V0), extra])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        warnings.simplefilter("error", RuntimeWarning)
        return zd.simulate(
            loop, times, initial_state=x0, backend=backend, rtol=rtol, atol=atol
        )


def _double_pole(e0, de0, t):
    return (e0 + (de0 + LAM * e0) * t) * np.exp(-LAM * t)


def test_the_hook_wraps_continuous_joints_only(arm):
    assert arm.wrapped_outputs == (True, False, True)
    assert arm.output_error(1, 3.0, -3.0) == 6.0  # the revolute pitch subtracts
    assert arm.output_error(0, 3.0, -3.0) == pytest.approx(6.0 - 2 * math.pi, 1e-15)
    assert arm.output_error(2, -3.1, 3.1) == pytest.approx(2 * math.pi - 6.2, 1e-15)
    y, yd = sp.symbols("y yd", real=True)
    assert arm.output_error(0, y, yd) == sp.atan2(sp.sin(y - yd), sp.cos(y - yd))
    assert arm.output_error(1, y, yd) == y - yd
    frame = zd.plants.from_urdf(arm.description.source, frame="hand")
    assert frame.wrapped_outputs == (False, False, False)
    assert zd.plants.from_urdf(zd.plants.example_urdf("ur5")).wrapped_outputs == (
        (False,) * 6
    )


def test_a_loop_without_wrapped_outputs_keeps_the_plain_junction():
    plant = zd.plants.pendulum()
    assert plant.wrapped_outputs == (False,)
    ref = zd.reference("sin(t)", 2)
    loop = zd.closed_loop(plant, zd.zd_controller(plant, 5.0), ref)
    assert [s.name for s in loop.syslist] == [plant.name, ref.name, "zd"]


@pytest.mark.parametrize("backend", ["python", "numba", "control"])
def test_joint_space_zd_tracks_through_pi_on_every_backend(arm, backend):
    loop = zd.closed_loop(arm, zd.zd_controller(arm, LAM), _reference())
    resp = _run(loop, arm, backend)
    for j in range(3):
        closed = _double_pole(OFFSETS[j], V0[j] - RATES[j], T)
        np.testing.assert_allclose(resp.outputs[f"e{j + 1}"], closed, atol=1e-8)
    # the paths did cross: the measured angles jumped by 2 pi, the joints did not
    yaw, roll = resp.outputs["y1"], resp.outputs["y3"]
    assert yaw[0] > 2.9 and yaw[-1] < -2.0 and roll[0] < -2.9 and roll[-1] > 2.0
    final = Q0 + RATES * T[-1] - OFFSETS
    np.testing.assert_allclose(np.unwrap(yaw)[-1], final[0], atol=1e-2)
    np.testing.assert_allclose(np.unwrap(roll)[-1], final[2], atol=1e-2)


def test_integral_zd_integrates_the_wrapped_error(arm):
    """Triple pole on xi = int e: xi = (b t + c t^2) exp(-lam t), xi(0) = 0.

    xi'(0) = b = e0 and xi''(0) = 2 c - 2 lam b = de0, and e = xi'.
    """
    ctrl = zd.zd_controller(arm, [[LAM] * 3] * 3, integral=True)
    resp = _run(zd.closed_loop(arm, ctrl, _reference()), arm)
    for j in range(3):
        b = OFFSETS[j]
        c = (V0[j] - RATES[j] + 2 * LAM * b) / 2
        closed = (b + 2 * c * T - LAM * (b * T + c * T**2)) * np.exp(-LAM * T)
        np.testing.assert_allclose(resp.outputs[f"e{j + 1}"], closed, atol=1e-8)


@pytest.mark.parametrize(
    "make",
    [
        lambda m: zd.zgd_controller(m, LAM, eta=10.0),
        lambda m: zd.gd_controller(m, LAM, eta=10.0),
        lambda m: zd.integral_zgd_controller(m, [[LAM] * 3] * 3, eta=10.0),
        lambda m: zd.zg_controller(m, LAM, eta=10.0, delta=1e-3),
        lambda m: zd.regularized_zd_controller(m, LAM, epsilon=1e-6),
        lambda m: zd.zd_controller(m, LAM, activation="sinh"),
    ],
    ids=["zgd", "gd", "izgd", "zg", "regularized", "activated"],
)
def test_every_law_turns_the_short_way_through_pi(arm, make):
    loop = zd.closed_loop(arm, make(arm), _reference())
    resp = _run(loop, arm, rtol=1e-8, atol=1e-9, times=SHORT)
    errors = np.array([resp.outputs[f"e{j}"] for j in (1, 2, 3)])
    # the long way round would be an error of about 2 pi at the crossing
    assert np.max(np.abs(errors)) < 0.5
    yaw = np.unwrap(resp.outputs["y1"])
    assert np.all(np.abs(yaw - (Q0[0] - OFFSETS[0] + RATES[0] * SHORT)) < 0.5)


class WrappedRotor(zd.AffineSystem):
    """A rotor ``theta' = omega, omega' = -omega + u`` whose angle wraps."""

    @property
    def wrapped_outputs(self):
        return (True,)


def _rotor():
    theta, omega = sp.symbols("theta omega", real=True)
    return WrappedRotor(
        [theta, omega], [omega, -omega], [[0], [1]], theta, name="rotor"
    )


def test_a_symbolic_wrapped_model_fuses_the_same_numbers():
    rotor = _rotor()
    design = zd.zd_design(rotor, LAM)
    assert design.error.has(sp.atan2)
    # from 3.0 to a path at -3.2 (+ 2 pi = 3.083): the short way is +0.083 rad
    loop = zd.closed_loop(
        rotor, zd.zd_controller(rotor, LAM), zd.reference("-3.2 + t", 2)
    )
    runs = {}
    for backend in ("python", "numba"):
        runs[backend] = zd.simulate(
            loop, T, initial_state=[3.0, 0.0], backend=backend, rtol=1e-11, atol=1e-12
        )
    assert runs["numba"].info.backend == "numba"
    e0 = 6.2 - 2 * math.pi
    closed = _double_pole(e0, -1.0, T)
    for resp in runs.values():
        np.testing.assert_allclose(resp.outputs["e"], closed, atol=1e-8)
        np.testing.assert_allclose(
            resp.outputs["y"], -3.2 + T + 2 * math.pi + closed, atol=1e-8
        )
    np.testing.assert_allclose(
        runs["numba"].outputs, runs["python"].outputs, rtol=1e-9, atol=1e-10
    )
