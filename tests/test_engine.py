"""The batch engine (run_batch) against the per-run path, run by run.

Every expected value comes from a second method: ``zd.simulate`` of each run
with ODEPACK's LSODA (whose outcome gives the expected status), and the
serial, one-thread run of the same call.
"""

import warnings

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim.engine import run_batch

T4 = np.linspace(0, 10, 1001)
INTEGRATORS = pytest.mark.parametrize("method", ["adams", "dopri5"])


@pytest.fixture(scope="module")
def fig4():
    """The Figure-4 loop: ZD, lambda = 10 x 4, linear output."""
    plant = zd.plants.flexible_joint()
    return zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )


@pytest.fixture(scope="module")
def zd_nonlinear():
    plant = zd.plants.flexible_joint(output="nonlinear")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(plant, [5, 5])
    return zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))


def per_run(loop, T, x0, params=None, rtol=1e-8, atol=1e-10):
    """Status, stop time and response of one run through zd.simulate (LSODA)."""
    resp = zd.simulate(
        loop, T, X0=x0, params=params, rtol=rtol, atol=atol, on_failure="return"
    )
    return resp.outcome.status, resp.outcome.t_stop, resp


@INTEGRATORS
def test_figure4_matches_per_run_path(fig4, method):
    X0 = np.random.default_rng(4).uniform(-1, 1, (6, 4))
    res = run_batch(fig4, T4, X0, rtol=1e-10, atol=1e-12, method=method)
    assert res.status == ["ok"] * 6
    assert res.methods == [method] * 6
    for i, x0 in enumerate(X0):
        status, _, resp = per_run(fig4, T4, x0, rtol=1e-10, atol=1e-12)
        assert status == "ok"
        np.testing.assert_allclose(res.states[i], resp.states, atol=1e-7)
        np.testing.assert_allclose(res.outputs[i], resp.outputs, atol=1e-6)
    # the ZD law makes every run track: |e(10 s)| is tiny
    assert np.max(np.abs(res.outputs[:, 2, -1])) < 1e-7


def test_auto_uses_adams_on_a_nonstiff_loop(fig4):
    res = run_batch(fig4, T4, np.zeros((1, 4)))
    assert res.methods == ["adams"]


def test_parameters_per_run_match_per_run_path(fig4):
    params = [{"K_s": 1.3, "J_l": 0.007}, {"K_s": 1.9, "m": 0.3}]
    x0 = np.array([0.2, 0.0, -0.1, 0.0])
    res = run_batch(fig4, T4, [x0, x0], params)
    for i, p in enumerate(params):
        _, _, ref = per_run(fig4, T4, x0, params=p)
        np.testing.assert_allclose(res.states[i], ref.states, atol=1e-6)
    # the two mismatched plants differ from each other
    assert np.max(np.abs(res.states[0] - res.states[1])) > 1e-3


def test_singular_statuses_match_per_run_path(zd_nonlinear):
    # a(x) ~ x1 - x3: x1 = x3 is singular at once; the others are ok or reach
    # the singular set later (as the per-run path finds)
    T = np.linspace(0, 5, 501)
    X0 = np.array(
        [
            [0.3, 0.0, 0.3, 0.0],
            [0.5, 0.0, 0.0, 0.0],
            [0.6, 0.0, -0.2, 0.0],
            [0.4, 1.0, 0.35, -1.0],
            [0.1, 0.0, 0.4, 0.0],
        ]
    )
    res = run_batch(zd_nonlinear, T, X0)
    expected = [per_run(zd_nonlinear, T, x0) for x0 in X0]
    assert res.status == [s for s, _, _ in expected]
    assert res.status.count("singular") >= 2 and "ok" in res.status
    np.testing.assert_allclose(res.t_stop, [t for _, t, _ in expected], atol=1e-5)
    err = res.errors[0]
    assert isinstance(err, zd.SingularityError)
    assert err.t == 0.0 and err.value == 0.0
    assert "L_G L_f^1 h" in str(err) and "zgd_controller" in str(err)
    # the same wording as the per-run path's
    assert str(err) == str(expected[0][2].outcome.error)
    # samples after the stop are NaN, before it finite
    k = np.searchsorted(T, res.t_stop[3])
    assert np.all(np.isfinite(res.outputs[3, :, :k]))
    assert np.all(np.isnan(res.outputs[3, :, k + 1 :]))


@INTEGRATORS
def test_diverging_run_matches_per_run_path(fig4, method):
    # a plant with a third of the nominal joint stiffness: the ZD law designed
    # for the nominal one no longer stabilizes the loop
    x0 = np.array([0.1, 0.0, 0.0, 0.0])
    bad = {"K_s": 0.5}
    res = run_batch(fig4, T4, [x0, x0], [{}, bad], divergence_bound=1e3, method=method)
    assert res.status == ["ok", "diverged"]
    assert isinstance(res.errors[1], zd.DivergenceError)
    # the per-run path with the same bound: the same status, the crossing of
    # the same bound located on each integrator's interpolant
    ref = zd.simulate(
        fig4, T4, X0=x0, params=bad, divergence_bound=1e3, on_failure="return"
    )
    assert ref.outcome.status == "diverged"
    assert res.t_stop[1] == pytest.approx(ref.outcome.t_stop, abs=1e-3)
    label = str(ref.outcome.error).split(" = ")[0]
    assert str(res.errors[1]).startswith(label)
    # without a bound: the plant is in Case I, so its guard has no |u| limit
    # (umax = inf) and neither path calls the blow-up a singularity
    status, t_stop, _ = per_run(fig4, T4, x0, params=bad)
    free = run_batch(fig4, T4, [x0], [bad], method=method)
    assert status != "singular" and free.status != ["singular"]
    assert t_stop > res.t_stop[1] and free.t_stop[0] > res.t_stop[1]


@INTEGRATORS
def test_step_limit_falls_back_to_lsoda(fig4, method):
    x0 = np.array([[0.5, 0.0, 0.0, 0.0]])
    # the limit bounds the whole run for every method: 1000 steps are too
    # few for the explicit methods over 10 s, enough for LSODA, to which
    # "auto" falls back
    auto = run_batch(fig4, T4, x0, max_steps=1000)
    assert auto.methods == ["LSODA"] and auto.status == ["ok"]
    _, _, ref = per_run(fig4, T4, x0[0])
    np.testing.assert_array_equal(auto.states[0], ref.states)
    only = run_batch(fig4, T4, x0, max_steps=1000, method=method)
    assert only.status == ["solver failure"]
    assert "step limit (1000 steps)" in str(only.errors[0])
    tight = run_batch(fig4, T4, x0, max_steps=300)
    assert tight.methods == ["LSODA"] and tight.status == ["solver failure"]


def test_stiff_zgd_loop_goes_to_lsoda():
    plant = zd.plants.flexible_joint(output="nonlinear")
    ctrl = zd.zgd_controller(plant, [10, 10], eta=1e6)
    loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    T = np.linspace(0, 2, 201)
    x0 = np.array([[0.5, 0, 0, 0, 0]])
    res = run_batch(loop, T, x0, backend="python")
    assert res.methods == ["LSODA"] and res.status == ["ok"]
    _, _, ref = per_run(loop, T, x0[0])
    np.testing.assert_array_equal(res.states[0], ref.states)
    stiff = run_batch(loop, T, x0, backend="python", method="adams")
    assert stiff.status == ["solver failure"]
    message = str(stiff.errors[0])
    assert "stiff" in message and "method='auto'" in message


@INTEGRATORS
def test_threads_chunks_and_output_selection_same_numbers(fig4, method):
    X0 = np.random.default_rng(11).uniform(-1, 1, (8, 4))
    one = run_batch(fig4, T4, X0, method=method)
    two = run_batch(
        fig4,
        T4,
        X0,
        threads=2,
        chunksize=3,
        store_states=False,
        outputs=["u", "e"],
        method=method,
    )
    assert two.states.shape == (8, 4, 0) and two.output_labels == ["u", "e"]
    np.testing.assert_array_equal(two.outputs[:, 0], one.outputs[:, 3])
    np.testing.assert_array_equal(two.outputs[:, 1], one.outputs[:, 2])
