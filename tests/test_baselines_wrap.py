"""The LQR and PID baselines on outputs that wrap modulo 2 pi: the short way round.

A continuous joint's angle (``atan2`` of its ``(cos, sin)`` pair) and any
model output named in ``wrapped_outputs`` is compared with its reference
through the model's ``output_error``. The expected values come from a second
model that does not wrap: the same arm with revolute joints (its states are
the unwrapped angles, so nothing can jump), a plain rotor for the symbolic
case, and a linear plant tracked exactly by the flat LQR (error zero).
A reference shifted by ``2 pi`` is the same reference for a wrapped output:
the torques must not change.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import robot_urdfs as urdfs
import sympy as sp

import zdcontrol as zd

Q0, V0, OFFSETS, RATES = urdfs.YPR_Q0, urdfs.YPR_V0, urdfs.YPR_OFFSETS, urdfs.YPR_RATES
T = np.linspace(0.0, 0.6, 25)
SHORT = np.linspace(0.0, 0.3, 13)  # both crossings (0.06 s, 0.12 s) inside
TURN = np.array([2 * math.pi, 0.0, -2 * math.pi])


@pytest.fixture(scope="module")
def arms(tmp_path_factory):
    folder = tmp_path_factory.mktemp("urdf")
    continuous = zd.plants.from_urdf(urdfs.write(folder, "ypr", urdfs.yaw_pitch_roll()))
    revolute = zd.plants.from_urdf(
        urdfs.write(folder, "twin", urdfs.yaw_pitch_roll("revolute"))
    )
    assert continuous.wrapped_outputs == (True, False, True)
    assert revolute.wrapped_outputs == (False,) * 3 and revolute.nq == 3
    return continuous, revolute


def _reference(shift=0.0):
    start = Q0 - OFFSETS + shift
    paths = [f"{q:.17g} + ({w:.17g})*t" for q, w in zip(start, RATES, strict=True)]
    return zd.reference(paths, 2)


def _run(model, ctrl, shift=0.0, times=T):
    loop = zd.closed_loop(model, ctrl, _reference(shift))
    x0 = np.concatenate([model.state(Q0, V0), np.zeros(loop.nstates - model.nstates)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        warnings.simplefilter("error", RuntimeWarning)
        return zd.simulate(loop, times, initial_state=x0, rtol=1e-10, atol=1e-12)


def _torques(model, resp):
    return np.array([resp.outputs[u] for u in model.inputs])


def _errors(resp):
    return np.array([resp.outputs[f"e{j}"] for j in (1, 2, 3)])


def _crossed(resp):
    yaw, roll = resp.outputs["y1"], resp.outputs["y3"]
    return yaw[0] > 2.9 and yaw[-1] < -2.0 and roll[0] < -2.9 and roll[-1] > 2.0


@pytest.mark.parametrize(
    "pose",
    [Q0, np.array([0.0, -0.4, -3.0])],
    ids=["near-the-path", "yaw-pi-away"],
)
def test_lqr_tracks_through_pi_as_its_revolute_twin(arms, pose):
    continuous, revolute = arms
    lqr = zd.lqr_tracker(continuous, xeq=continuous.state(pose))
    twin = zd.lqr_tracker(revolute, xeq=revolute.state(pose))
    np.testing.assert_allclose(lqr.K, twin.K, rtol=1e-9, atol=1e-9)
    resp = _run(continuous, lqr)
    expected = _run(revolute, twin)
    assert _crossed(resp)
    np.testing.assert_allclose(
        _torques(continuous, resp), _torques(revolute, expected), atol=1e-7
    )
    np.testing.assert_allclose(_errors(resp), _errors(expected), atol=1e-8)
    assert np.max(np.abs(_errors(resp))) <= np.max(np.abs(OFFSETS)) + 1e-9


def test_lqr_reads_a_reference_shifted_by_two_pi_as_the_same(arms):
    continuous = arms[0]
    lqr = zd.lqr_tracker(continuous, xeq=continuous.state(Q0))
    resp, shifted = _run(continuous, lqr), _run(continuous, lqr, TURN)
    np.testing.assert_allclose(
        _torques(continuous, shifted), _torques(continuous, resp), atol=1e-9
    )
    np.testing.assert_allclose(_errors(shifted), _errors(resp), atol=1e-9)


def test_decentralized_pid_reads_the_wrapped_loop_errors(arms):
    continuous, revolute = arms
    gains = (400.0, 50.0, 40.0, 0.05)
    resp = _run(continuous, zd.decentralized_pid(continuous, *gains), times=SHORT)
    expected = _run(revolute, zd.decentralized_pid(revolute, *gains), times=SHORT)
    pid = zd.decentralized_pid(continuous, *gains)
    shifted = _run(continuous, pid, TURN, times=SHORT)
    assert _crossed(resp)
    assert np.max(np.abs(_errors(resp))) < 0.2  # the long way would be 2 pi
    for other, model in ((expected, revolute), (shifted, continuous)):
        np.testing.assert_allclose(
            _torques(continuous, resp), _torques(model, other), atol=1e-7
        )


class WrappedRotor(zd.AffineSystem):
    """A rotor ``theta' = omega, omega' = -omega + u`` whose angle wraps."""

    @property
    def wrapped_outputs(self):
        return (True,)


def _rotor(kind):
    theta, omega = sp.symbols("theta omega", real=True)
    return kind([theta, omega], [omega, -omega], [[0], [1]], theta, name="rotor")


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_a_symbolic_wrapped_model_gets_the_wrapped_lqr(backend):
    """The rotor is linear: the flat LQR started on the path tracks it exactly.

    The path ``3 + t`` crosses ``pi`` at ``t = 0.14``; given as ``3 - 2 pi +
    t`` it is the same path of the wrapped angle, and the plain rotor (no
    wrap) tracking ``3 + t`` is the expected loop.
    """
    times = np.linspace(0.0, 1.0, 21)
    runs = {}
    for kind, path in (
        (WrappedRotor, f"{3 - 2 * math.pi:.17g} + t"),
        (zd.AffineSystem, "3 + t"),
    ):
        rotor = _rotor(kind)
        lqr = zd.lqr_tracker(rotor, xeq=[3.0, 0.0], ueq=[0.0])
        loop = zd.closed_loop(rotor, lqr, zd.reference(path, 2))
        x0 = np.r_[3.0, 1.0, np.zeros(loop.nstates - 2)]
        runs[kind] = zd.simulate(
            loop, times, initial_state=x0, backend=backend, rtol=1e-11, atol=1e-12
        )
    wrapped, plain = runs[WrappedRotor], runs[zd.AffineSystem]
    assert wrapped.info.backend == backend
    np.testing.assert_allclose(wrapped.outputs["e"], 0.0, atol=1e-9)
    np.testing.assert_allclose(wrapped.outputs["y"], 3.0 + times, atol=1e-9)
    np.testing.assert_allclose(wrapped.outputs["u"], plain.outputs["u"], atol=1e-9)
