"""The sampled-data loop: signal names, convergence to the continuous loop,
and agreement with an independent hand-written sampled loop."""

import numpy as np
import pytest
from conftest import hand_rhs
from scipy.integrate import solve_ivp

import zdcontrol as zd
from zdcontrol.digital import simulate_sampled

PATH = "pi*sin(t)/4 + pi/4"


def _ref_by_hand(t):
    """yd and its first four derivatives, typed by hand."""
    s, c = np.sin(t), np.cos(t)
    k = np.pi / 4
    return np.array([k * s + k, k * c, -k * s, -k * c, k * s])


@pytest.fixture(scope="module")
def setup(fj_linear):
    return fj_linear, zd.zd_controller(fj_linear, 10), zd.reference(PATH, 4)


def test_signal_names_are_the_loops(setup):
    plant, ctrl, ref = setup
    tp = np.linspace(0, 0.1, 11)
    resp = simulate_sampled(plant, ctrl, ref, 1e-2, tp)
    loop = zd.closed_loop(plant, ctrl, ref)
    assert resp.output_labels == loop.output_labels
    assert resp.time.tolist() == tp.tolist()
    assert resp.samples == 10 and resp.cost_per_sample > 0


def _hand_loop(ctrl, T, horizon, p, saturation=np.inf, delay=0):
    """A sampled loop written without zdcontrol.digital: scipy, one interval at
    a time, the law evaluated by python-control on the continuous block."""
    x = np.zeros(4)
    times, ys = [0.0], [x[0] + x[2]]
    pending = 0.0
    for k in range(round(horizon / T)):
        t = k * T
        v = np.concatenate([x, _ref_by_hand(t)])
        command = float(np.asarray(ctrl.output(t, [], v))[0])
        held = pending if delay else command
        pending = command
        u = min(max(held, -saturation), saturation)
        sol = solve_ivp(
            lambda _t, z, u=u: hand_rhs(z, u, p),
            (t, t + T),
            x,
            rtol=1e-11,
            atol=1e-13,
            method="DOP853",
        )
        x = sol.y[:, -1]
        times.append(t + T)
        ys.append(x[0] + x[2])
    return np.array(times), np.array(ys)


@pytest.mark.parametrize(
    "saturation, delay", [(None, 0), (1.0, 0), (None, 1)], ids=["plain", "sat", "delay"]
)
def test_agrees_with_a_hand_written_sampled_loop(setup, table1, saturation, delay):
    plant, ctrl, ref = setup
    T, horizon = 1e-2, 1.5
    times, y_hand = _hand_loop(
        ctrl, T, horizon, table1, np.inf if saturation is None else saturation, delay
    )
    resp = simulate_sampled(
        plant, ctrl, ref, T, times, saturation=saturation, delay=delay
    )
    scale = np.max(np.abs(y_hand))
    assert np.max(np.abs(resp.outputs[0] - y_hand)) < 1e-8 * scale
    if saturation is not None:
        assert np.max(np.abs(resp.outputs[3])) > saturation  # the command, unclipped


def test_converges_to_the_continuous_loop_as_T_shrinks(setup):
    plant, ctrl, ref = setup
    tp = np.linspace(0.0, 1.5, 151)
    cont = zd.simulate(zd.closed_loop(plant, ctrl, ref), tp, rtol=1e-10, atol=1e-12)
    gaps = []
    for T in (4e-3, 2e-3, 1e-3):
        resp = simulate_sampled(plant, ctrl, ref, T, tp)
        gaps.append(np.max(np.abs(resp.outputs[0] - cont.outputs[0])))
    ratios = [gaps[0] / gaps[1], gaps[1] / gaps[2]]
    # the zero-order hold is a first-order approximation: halving T halves the gap
    assert all(1.8 < r < 2.2 for r in ratios), (gaps, ratios)


def test_noise_is_seeded_and_quantization_shows(setup):
    plant, ctrl, ref = setup
    tp = np.linspace(0.0, 0.6, 61)
    args = (plant, ctrl, ref, 2e-3, tp)
    a = simulate_sampled(*args, noise=1e-4, seed=3)
    b = simulate_sampled(*args, noise=1e-4, seed=3)
    c = simulate_sampled(*args, noise=1e-4, seed=4)
    assert np.array_equal(a.outputs, b.outputs)
    assert not np.array_equal(a.outputs, c.outputs)
    exact = simulate_sampled(*args)
    coarse = simulate_sampled(*args, quantization=1024)
    fine = simulate_sampled(*args, quantization=2**20)
    late = tp >= 0.4
    gap = lambda r: np.max(np.abs(r.outputs[2][late] - exact.outputs[2][late]))  # noqa: E731
    assert gap(fine) < gap(coarse) / 50


def test_delay_holds_zero_over_the_first_sample(setup):
    plant, ctrl, ref = setup
    tp = np.linspace(0.0, 0.02, 21)
    resp = simulate_sampled(plant, ctrl, ref, 1e-2, tp, delay=1)
    nodelay = simulate_sampled(plant, ctrl, ref, 1e-2, tp)
    assert np.all(resp.outputs[3][tp < 1e-2] == 0.0)
    assert resp.outputs[3][-2] == pytest.approx(nodelay.outputs[3][0])


def test_the_sampled_law_honours_umax(fj_linear):
    # a ZD law limited to |u| <= 1.5: the sampled loop stops as singular at
    # a sample whose command (python-control's continuous block of the same
    # law without the limit) is beyond it, having applied only commands
    # within it
    ctrl = zd.zd_controller(fj_linear, 10, umax=1.5)
    ref = zd.reference(PATH, 4)
    T = np.linspace(0, 2, 201)
    resp = simulate_sampled(fj_linear, ctrl, ref, 1e-2, T, on_failure="return")
    out = resp.outcome
    assert out.status == "singular" and isinstance(out.error, zd.SingularityError)
    # the message names the command limit and the command, not the divisor
    assert "exceeds the limit umax = 1.5" in out.message
    assert "fell below" not in out.message.split(";")[0]
    size = float(out.message.split("|u| = ")[1].split(" ")[0])
    assert size > 1.5
    assert np.max(np.abs(resp.outputs[3])) <= 1.5
    k = round(out.t_stop / 1e-2)
    assert out.t_stop == pytest.approx(k * 1e-2, abs=1e-12)
    # the same law without the limit, evaluated by python-control
    free = zd.zd_controller(fj_linear, 10)
    v = np.concatenate([out.error.x, _ref_by_hand(out.t_stop)])
    assert abs(float(np.asarray(free.output(out.t_stop, [], v))[0])) > 1.5
    # the continuous loop meets the limit within the same sample period
    cont = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref), T, on_failure="return")
    assert cont.outcome.status == "singular"
    assert 0 <= out.t_stop - cont.outcome.t_stop < 2e-2
