"""The batch engine against the per-run path (zd.simulate, LSODA), run by run.

Every expected value comes from a second method: ``zd.simulate`` of each run
(ODEPACK's LSODA with the analytic Jacobian), whose outcome (ok, or the
exception it raises) gives the expected status, and closed forms for the
integrator on ``dx/dt = -x``.
"""

import warnings

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim.backends.batch import param_matrix, run_batch
from zdcontrol.sim.kernels import adams, dopri
from zdcontrol.sim.kernels.batch import batch_kernel

pytest.importorskip("numba")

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
    """Status, stop time and response of one run through zd.simulate."""
    try:
        resp = zd.simulate(
            loop, T, X0=x0, params=params, rtol=rtol, atol=atol, backend="compiled"
        )
    except zd.SingularityError as exc:
        return "singular", exc.t, None
    except zd.SimulationError as exc:
        return "solver failure", exc.t, None
    return "ok", T[-1], resp


@INTEGRATORS
def test_figure4_matches_per_run_path(fig4, method):
    kernel = batch_kernel(fig4)
    X0 = np.random.default_rng(4).uniform(-1, 1, (6, 4))
    res = run_batch(
        kernel,
        T4,
        X0,
        kernel.compiled.param_vector(),
        rtol=1e-10,
        atol=1e-12,
        method=method,
    )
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
    kernel = batch_kernel(fig4)
    res = run_batch(kernel, T4, np.zeros((1, 4)), kernel.compiled.param_vector())
    assert res.methods == ["adams"]


def test_figure4_default_tolerances_and_responses(fig4):
    kernel = batch_kernel(fig4)
    X0 = np.random.default_rng(7).uniform(-1, 1, (3, 4))
    res = run_batch(kernel, T4, X0, kernel.compiled.param_vector())
    responses = res.responses(kernel)
    for x0, resp in zip(X0, responses, strict=True):
        _, _, ref = per_run(fig4, T4, x0)
        assert resp.outcome == zd.RunOutcome("ok", 10.0)
        assert resp.output_labels == ref.output_labels
        np.testing.assert_allclose(resp.states, ref.states, atol=1e-6)


def test_parameters_per_run_match_per_run_path(fig4):
    kernel = batch_kernel(fig4)
    params = [{"K_s": 1.3, "J_l": 0.007}, {"K_s": 1.9, "m": 0.3}]
    x0 = np.array([0.2, 0.0, -0.1, 0.0])
    res = run_batch(kernel, T4, [x0, x0], param_matrix(kernel, params, 2))
    for i, p in enumerate(params):
        _, _, ref = per_run(fig4, T4, x0, params=p)
        np.testing.assert_allclose(res.states[i], ref.states, atol=1e-6)
    # the two mismatched plants differ from each other
    assert np.max(np.abs(res.states[0] - res.states[1])) > 1e-3


def test_singular_statuses_match_per_run_path(zd_nonlinear):
    # (Dormand–Prince's singular runs: test_diverging_run_matches_per_run_path)
    method = "auto"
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
    kernel = batch_kernel(zd_nonlinear)
    res = run_batch(kernel, T, X0, kernel.compiled.param_vector(), method=method)
    expected = [per_run(zd_nonlinear, T, x0) for x0 in X0]
    assert res.status == [s for s, _, _ in expected]
    assert res.status.count("singular") >= 2 and "ok" in res.status
    np.testing.assert_allclose(res.t_stop, [t for _, t, _ in expected], atol=1e-5)
    err = res.errors[0]
    assert isinstance(err, zd.SingularityError)
    assert err.t == 0.0 and err.value == 0.0
    assert "L_G L_f^1 h" in str(err) and "zgd_controller" in str(err)
    # samples after the stop are NaN, before it finite
    k = np.searchsorted(T, res.t_stop[3])
    assert np.all(np.isfinite(res.outputs[3, :, :k]))
    assert np.all(np.isnan(res.outputs[3, :, k + 1 :]))


@INTEGRATORS
def test_diverging_run_matches_per_run_path(fig4, method):
    # a plant with a third of the nominal joint stiffness: the ZD law designed
    # for the nominal one no longer stabilizes the loop
    kernel = batch_kernel(fig4)
    x0 = np.array([0.1, 0.0, 0.0, 0.0])
    bad = {"K_s": 0.5}
    P = param_matrix(kernel, [{}, bad], 2)
    res = run_batch(kernel, T4, [x0, x0], P, divergence_bound=1e3, method=method)
    assert res.status == ["ok", "diverged"]
    assert isinstance(res.errors[1], zd.DivergenceError)
    assert "divergence bound" in str(res.errors[1])
    # the per-run path: the first sample out of the bound (it has no bound,
    # and runs on until the law exceeds its guard's ratio, at t ~ 3.4 s)
    _, _, ref = per_run(fig4, T4[:301], x0, params=bad)
    over = np.any(np.abs(ref.states) > 1e3, axis=0) | np.any(
        np.abs(ref.outputs) > 1e3, axis=0
    )
    first = T4[np.argmax(over)]
    assert first - 0.01 - 1e-12 <= res.t_stop[1] <= first + 1e-12
    # without a bound: the plant is in Case I, so its guard has no |u| limit
    # (umax = inf) and neither path calls the blow-up a singularity
    status, t_stop, _ = per_run(fig4, T4, x0, params=bad)
    free = run_batch(kernel, T4, [x0], P[1:], method=method)
    assert status != "singular" and free.status != ["singular"]
    assert t_stop > first and free.t_stop[0] > first
    # the same through the LSODA path
    lsoda = run_batch(kernel, T4, [x0, x0], P, divergence_bound=1e3, method="LSODA")
    assert lsoda.status == res.status and lsoda.methods == ["LSODA"] * 2
    assert lsoda.t_stop[1] == pytest.approx(first)


@INTEGRATORS
def test_step_limit_falls_back_to_lsoda(fig4, method):
    kernel = batch_kernel(fig4)
    x0 = np.array([[0.5, 0.0, 0.0, 0.0]])
    p = kernel.compiled.param_vector()
    auto = run_batch(kernel, T4, x0, p, max_steps=50)
    assert auto.methods == ["LSODA"] and auto.status == ["ok"]
    _, _, ref = per_run(fig4, T4, x0[0])
    np.testing.assert_array_equal(auto.states[0], ref.states)
    only = run_batch(kernel, T4, x0, p, max_steps=50, method=method)
    assert only.status == ["solver failure"]
    assert "method='auto'" in str(only.errors[0])


def test_stiff_zgd_loop_goes_to_lsoda():
    plant = zd.plants.flexible_joint(output="nonlinear")
    ctrl = zd.zgd_controller(plant, [10, 10], eta=1e6)
    loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    kernel = batch_kernel(loop)
    T = np.linspace(0, 2, 201)
    x0 = np.array([[0.5, 0, 0, 0, 0]])
    res = run_batch(kernel, T, x0, kernel.compiled.param_vector())
    assert res.methods == ["LSODA"] and res.status == ["ok"]
    _, _, ref = per_run(loop, T, x0[0])
    np.testing.assert_allclose(res.states[0], ref.states, atol=1e-9)


@INTEGRATORS
def test_threads_and_output_selection_same_numbers(fig4, method):
    kernel = batch_kernel(fig4)
    X0 = np.random.default_rng(11).uniform(-1, 1, (8, 4))
    p = kernel.compiled.param_vector()
    one = run_batch(kernel, T4, X0, p, threads=1, method=method)
    two = run_batch(
        kernel,
        T4,
        X0,
        p,
        threads=2,
        store_states=False,
        outputs=["u", "e"],
        method=method,
    )
    assert two.states.shape == (8, 4, 0) and two.output_labels == ["u", "e"]
    np.testing.assert_array_equal(two.outputs[:, 0], one.outputs[:, 3])
    np.testing.assert_array_equal(two.outputs[:, 1], one.outputs[:, 2])


@pytest.mark.parametrize("integrate", [adams.integrate_run, dopri.integrate_run])
def test_integrator_closed_form(integrate):
    # dx/dt = -x and dx/dt = cos t as plain Python: exp(-t) and sin t
    def rhs(t, x, p, T, U, out):
        out[0] = -x[0]
        out[1] = np.cos(t)
        return 0

    def outputs(t, x, p, T, U, y):
        y[0], y[1] = x[0], x[1]
        return 0

    ts = np.linspace(0, 3, 31)
    X, Y, fail = np.zeros((2, 31)), np.zeros((2, 31)), np.zeros(2)
    code, t_stop, _, steps = integrate(
        rhs,
        outputs,
        ts,
        np.array([1.0, 0.0]),
        np.zeros(0),
        ts,
        np.zeros((0, 31)),
        1e-9,
        1e-12,
        np.inf,
        10_000,
        True,
        2,
        np.array([0, 1]),
        X,
        Y,
        fail,
    )
    assert code == dopri.OK and t_stop == 3.0 and 0 < steps < 400
    np.testing.assert_allclose(Y[0], np.exp(-ts), rtol=1e-7)
    np.testing.assert_allclose(Y[1], np.sin(ts), atol=1e-8)
