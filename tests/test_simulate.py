"""simulate: call conventions, run outcomes, truthful failures, same on every backend.

Expected values are closed forms derived by hand: x' = x from x(0) = 1 is
e^t (it crosses 100 at ln 100); x' = x^2 from x(0) = 1 is 1/(1 - t) (it
blows up at t = 1); the Figure-3 tracking error decays to zero.
"""

import math
import warnings

import control as ct
import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim import cache, compiled

BACKENDS = ["control", "python", "numba"]


def scalar_loop(rhs: str, name: str, x: str = "x", output: str = "x"):
    """A one-state plant ``x' = rhs``, ``y = output``, input ``u = 0 * y``."""
    blk = zd.AffineSystem([x], [rhs], [1], output).to_iosys(name="p")
    k = ct.ss([], [], [], [[0.0]], inputs="y", outputs="u", name="k")
    return ct.interconnect(
        [blk, k],
        connections=[["k.y", "p.y"], ["p.u", "k.u"]],
        outlist=["p.y"],
        outputs=["y"],
        name=name,
        check_unused=False,
    )


@pytest.fixture(scope="module")
def grow():
    return scalar_loop("x", "grow")


@pytest.fixture(scope="module")
def blow():
    return scalar_loop("x**2", "blow")


@pytest.fixture(scope="module")
def fig3(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    return zd.closed_loop(fj_linear, ctrl, zd.reference("pi*sin(t)/4 + pi/4", 4))


@pytest.mark.parametrize("backend", BACKENDS)
def test_ok_run_has_outcome_and_info(fig3, backend):
    T = np.linspace(0, 2, 21)
    resp = zd.simulate(fig3, T, backend=backend)
    assert resp.outcome == zd.RunOutcome("ok", 2.0)
    assert resp.info.backend == backend
    assert resp.info.integration_time > 0
    assert resp.success
    assert abs(resp.outputs[2, -1]) < 1e-3


def test_positional_order_of_python_control(fig3):
    T = np.linspace(0, 1, 11)
    x0 = [0.1, 0, 0, 0]
    a = zd.simulate(fig3, T, 0, x0, {"K_s": 1.7}, backend="python")
    b = zd.simulate(fig3, T, X0=x0, params={"K_s": 1.7}, backend="python")
    np.testing.assert_array_equal(a.outputs, b.outputs)
    assert a.states[0, 0] == 0.1
    with pytest.raises(zd.ArgumentError, match="not both"):
        zd.simulate(fig3, T, initial_state=x0, X0=x0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_divergence_same_on_every_backend(grow, backend):
    T = np.linspace(0, 10, 101)
    resp = zd.simulate(
        grow,
        T,
        X0=[1.0],
        backend=backend,
        divergence_bound=100.0,
        on_failure="return",
    )
    assert resp.outcome.status == "diverged"
    assert resp.outcome.t_stop == pytest.approx(math.log(100.0), abs=1e-5)
    assert isinstance(resp.outcome.error, zd.DivergenceError)
    np.testing.assert_allclose(resp.outcome.error.x, [100.0], rtol=1e-5)
    # truncated to the samples before the crossing, which follow e^t
    assert resp.time[-1] == pytest.approx(4.6)
    np.testing.assert_allclose(resp.states[0], np.exp(resp.time), rtol=1e-6)
    assert not resp.success
    with pytest.raises(zd.DivergenceError, match="divergence bound 100") as info:
        zd.simulate(grow, T, X0=[1.0], backend=backend, divergence_bound=100.0)
    assert info.value.t == pytest.approx(math.log(100.0), abs=1e-5)


@pytest.mark.parametrize("backend", BACKENDS)
def test_output_beyond_the_bound_at_a_sample(backend):
    # y = 3 x = 3 e^t passes 100 at t = ln(100/3) = 3.51 (first sample 3.6),
    # long before the state x = e^t does (t = 4.61): outputs are checked at
    # the samples.
    loop = scalar_loop("x", "grow3", output="3*x")
    T = np.linspace(0, 10, 101)
    resp = zd.simulate(
        loop,
        T,
        X0=[1.0],
        backend=backend,
        divergence_bound=100.0,
        on_failure="return",
    )
    assert resp.outcome.status == "diverged"
    assert resp.outcome.t_stop == pytest.approx(3.6)
    assert "|y|" in resp.outcome.message
    assert resp.time[-1] == pytest.approx(3.5)


# (python-control's LSODA takes ~7 s to creep up to x ~ 1e154: not run here)
@pytest.mark.parametrize(
    ("backend", "method"),
    [("control", "RK45"), ("python", "LSODA"), ("python", "RK45"), ("numba", "LSODA")],
)
def test_blow_up_reports_true_time_and_state(blow, backend, method):
    T = np.linspace(0, 2, 21)
    resp = zd.simulate(
        blow, T, X0=[1.0], backend=backend, method=method, on_failure="return"
    )
    # a state grown without bound: diverged, and no method is advised
    assert resp.outcome.status == "diverged"
    error = resp.outcome.error
    assert isinstance(error, zd.DivergenceError)
    assert "grew without bound" in str(error) and "method=" not in str(error)
    # x = 1/(1 - t): the solver stops just before t = 1, with a huge x there
    # (the last state it tried), not at the last sample (0.9) or with x = 0
    assert error.t == pytest.approx(1.0, abs=1e-6)
    assert error.x[0] > 1e6
    assert resp.outcome.t_stop == error.t
    early = resp.time < 0.95
    assert early.sum() == 10
    np.testing.assert_allclose(
        resp.states[0][early], 1 / (1 - resp.time[early]), rtol=1e-5
    )
    assert resp.time[-1] <= error.t


@pytest.mark.parametrize("backend", BACKENDS)
def test_singularity_returned_or_raised(fj_nonlinear, backend):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(fj_nonlinear, [5, 5])
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    T = np.linspace(0, 1, 11)
    x0 = {"x1": 0.3, "x3": 0.3}  # the divisor a(x) ~ x1 - x3 is zero
    resp = zd.simulate(loop, T, X0=x0, backend=backend, on_failure="return")
    assert resp.outcome.status == "singular"
    assert resp.outcome.t_stop == 0.0
    assert resp.time.size == 1
    with pytest.raises(zd.SingularityError, match="divides by it"):
        zd.simulate(loop, T, X0=x0, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_sqrt_and_log_loops_run_where_control_runs(fj_linear, backend):
    # The reference sqrt(1.2 - t) has a derivative that is infinite at
    # t = 1.2 (beyond the horizon); log(x) with x(0) = 1 is undefined at 0:
    # evaluating either at a made-up point must not stop the run.
    T = np.linspace(0, 1, 11)
    ref = zd.reference("sqrt(1.2 - t)", 4)
    loop = zd.closed_loop(fj_linear, zd.zd_controller(fj_linear, 10), ref)
    resp = zd.simulate(loop, T, backend=backend)
    assert resp.outcome.ok
    log_loop = scalar_loop("-log(x)", "log-loop")
    resp = zd.simulate(log_loop, T, X0=[1.0], backend=backend)
    # x' = -log(x) from 1 stays at its equilibrium x = 1
    np.testing.assert_allclose(resp.states[0], 1.0, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_nan_input_and_nan_initial_state_are_named(fj_linear, backend):
    loop = zd.closed_loop(
        fj_linear,
        zd.zd_controller(fj_linear, 10),
        zd.reference("sin(t)", 4),
        disturbance=True,
    )
    T = np.linspace(0, 1, 11)
    with pytest.raises(zd.ArgumentError, match=r"inputs\['d'\] has 5 NaN"):
        zd.simulate(loop, T, inputs={"d": lambda t: np.where(t > 0.5, np.nan, 0)})
    with pytest.raises(zd.ArgumentError, match="initial state of 'x1'"):
        zd.simulate(loop, T, X0={"x1": float("nan")}, backend=backend)
    with pytest.raises(zd.ArgumentError, match="the initial state has 1 NaN"):
        zd.simulate(loop, T, X0=[0, np.nan, 0, 0], backend=backend)


@pytest.mark.parametrize("backend", ["control", "python"])
def test_plot_without_inputs(fig3, backend):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    resp = zd.simulate(fig3, np.linspace(0, 1, 11), backend=backend)
    resp.plot()
    plt.close("all")


def test_auto_chooses_python_then_numba(tmp_path, monkeypatch):
    # an empty disk cache: numba's code for this loop is not known yet
    monkeypatch.setenv("ZDCONTROL_CACHE_DIR", str(tmp_path))
    loop = scalar_loop("-3*x", "auto-choice")
    T = np.linspace(0, 1, 11)
    runs = [zd.simulate(loop, T, X0=[1.0]) for _ in range(cache.AUTO_NUMBA_RUNS)]
    assert runs[0].info.backend == "python"
    assert runs[-1].info.backend == "numba"
    assert zd.simulate(loop, T, X0=[1.0]).info.backend == "numba"
    np.testing.assert_allclose(runs[0].states.reshape(-1), np.exp(-3 * T), rtol=1e-6)
    for resp in runs:  # the same numbers either way, to the last bit
        np.testing.assert_array_equal(resp.states, runs[0].states)


def test_compiled_alias(fig3):
    resp = zd.simulate(fig3, np.linspace(0, 0.5, 6), backend="compiled")
    assert resp.info.backend == ("numba" if compiled.numba_available() else "python")
