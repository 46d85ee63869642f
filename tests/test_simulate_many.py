"""simulate_many: many runs of one loop; the executor never changes the numbers.

Expected values: zd.simulate run by run (method="LSODA" is the same
integrator on both entry points, so the arrays are equal to the last bit),
and the serial run of the same call (every executor gives its arrays).
"""

import os
import signal
import sys
import warnings
import weakref
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import control as ct
import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim import execute as execute_module


@pytest.fixture(scope="module")
def loop(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    return zd.closed_loop(fj_linear, ctrl, zd.reference("pi*sin(t)/4 + pi/4", 4))


@pytest.fixture(scope="module")
def starts():
    rng = np.random.default_rng(4)
    names = ["x1", "x2", "x3", "x4"]
    return [dict(zip(names, v, strict=True)) for v in rng.uniform(-1, 1, (6, 4))]


T = np.linspace(0, 1, 51)


def test_three_processes_equal_serial_runs(loop, starts):
    serial = [zd.simulate(loop, T, X0=x0, backend="python") for x0 in starts]
    with ProcessPoolExecutor(3) as pool:
        runs = zd.simulate_many(
            loop,
            T,
            starts,
            executor=pool,
            progress=False,
            backend="python",
            method="LSODA",
            chunksize=1,
        )
    assert len(runs) == len(starts)
    for run, ref in zip(runs, serial, strict=True):
        np.testing.assert_array_equal(run.states, ref.states)
        np.testing.assert_array_equal(run.outputs, ref.outputs)
        assert run.output_labels == ref.output_labels


def test_int_executor_and_numba(loop, starts):
    serial = zd.simulate_many(
        loop, T, X0s=starts[:3], progress=False, backend="numba", method="LSODA"
    )
    pooled = zd.simulate_many(
        loop,
        T,
        X0s=starts[:3],
        executor=2,
        progress=False,
        backend="numba",
        method="LSODA",
    )
    assert {r.info.backend for r in serial + pooled} == {"numba"}
    for a, b in zip(serial, pooled, strict=True):
        np.testing.assert_array_equal(a.outputs, b.outputs)
    control = zd.simulate(loop, T, X0=starts[0], backend="control")
    np.testing.assert_allclose(serial[0].outputs, control.outputs, atol=1e-6)


def test_parameter_sets_and_combined_response(loop):
    params = [{"K_s": 1.4}, {"K_s": 1.61}, {"K_s": 1.8}]
    combined = zd.simulate_many(
        loop,
        T,
        params=params,
        combine=True,
        progress=False,
        backend="python",
        method="LSODA",
    )
    assert isinstance(combined, ct.TimeResponseData)
    assert combined.ntraces == 3
    assert combined.outputs.shape == (8, 3, T.size)
    for i, p in enumerate(params):
        one = zd.simulate(loop, T, params=p, backend="python")
        np.testing.assert_array_equal(combined.outputs[:, i, :], one.outputs)
    # the ZD law cancels the plant exactly only for the nominal K_s, so the
    # model-mismatch runs must differ from it
    assert not np.allclose(combined.outputs[2, 0], combined.outputs[2, 1])


def test_errors_returned_in_place(fj_nonlinear):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(fj_nonlinear, [5, 5])
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    starts = [{"x1": 0.5}, {"x1": 0.3, "x3": 0.3}]
    runs = zd.simulate_many(
        loop, T, X0s=starts, on_failure="return", progress=False, backend="python"
    )
    assert runs[0].outcome.status == "ok"
    assert runs[0].time.size == T.size
    assert runs[1].outcome.status == "singular"
    assert runs[1].outcome.t_stop == 0.0
    error = runs[1].outcome.error
    assert isinstance(error, zd.SingularityError) and error.t == 0.0
    np.testing.assert_array_equal(error.x, [0.3, 0, 0.3, 0])
    # truncated to the samples reached: only the first one here
    assert runs[1].time.size == 1
    with pytest.raises(zd.SingularityError):
        zd.simulate_many(loop, T, X0s=starts, progress=False, backend="python")


def test_progress_counter_without_tqdm(loop, starts, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    zd.simulate_many(loop, T, X0s=starts[:3], progress=True, backend="python")
    assert "3/3 runs" in capsys.readouterr().err


def test_bad_arguments(loop, starts):
    with pytest.raises(zd.ArgumentError, match="params has 1"):
        zd.simulate_many(loop, T, X0s=starts[:2], params=[{}], progress=False)
    with pytest.raises(zd.ArgumentError, match="on_failure"):
        zd.simulate_many(loop, T, on_failure="ignore", progress=False)
    with pytest.raises(TypeError, match="jit"):
        zd.simulate_many(loop, T, jit=False, progress=False)


class _Finalized:
    """An object whose finalizer sends SIGINT to this process."""


def _interrupt_inside_a_finalizer():
    # Python's default handler raises KeyboardInterrupt in the finalizer's
    # frame, where it is printed as ignored and lost
    obj = _Finalized()
    weakref.finalize(obj, os.kill, os.getpid(), signal.SIGINT)
    del obj


@pytest.mark.parametrize("executor", [2, "threads"])
def test_ctrl_c_on_a_pool_cancels_and_raises_once(loop, executor, monkeypatch, capfd):
    # SIGINT arrives, deterministically, when the first chunk is back, and
    # inside a weakref finalizer: the sweep must still stop with one
    # KeyboardInterrupt, no traceback printed, the pending chunks cancelled
    long_T = np.linspace(0, 20, 201)
    zd.simulate(loop, long_T, backend="python")  # compiled before the pool
    seen = []

    def update(self, n):
        seen.append(n)
        if len(seen) == 1:
            _interrupt_inside_a_finalizer()

    monkeypatch.setattr(execute_module.Progress, "update", update)
    pool = ThreadPoolExecutor(2) if executor == "threads" else executor
    try:
        with pytest.raises(KeyboardInterrupt):
            zd.simulate_many(
                loop,
                long_T,
                [{"x1": 0.01 * i} for i in range(200)],
                executor=pool,
                chunksize=1,
                backend="python",
                progress=False,
            )
    finally:
        if executor == "threads":
            pool.shutdown(cancel_futures=True)
    assert 1 <= len(seen) < 200
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_edge_arguments(loop):
    with pytest.raises(zd.ArgumentError, match="initial_states is empty"):
        zd.simulate_many(loop, T, [], progress=False)
    with pytest.raises(zd.ArgumentError, match="chunksize must be >= 1"):
        zd.simulate_many(loop, T, chunksize=0, progress=False)
    with pytest.raises(zd.ArgumentTypeError, match="chunksize must be an integer"):
        zd.simulate_many(loop, T, chunksize=2.5, progress=False)
    with pytest.raises(zd.ArgumentTypeError, match="executor must be"):
        zd.simulate_many(loop, T, executor="2", progress=False)
    with pytest.raises(zd.ArgumentTypeError, match="got a dict"):
        zd.simulate_many(loop, T, {"x1": 0.1}, progress=False)
    with pytest.raises(zd.ArgumentError, match="not both"):
        zd.simulate_many(loop, T, [None], X0s=[None], progress=False)


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_the_executor_never_changes_the_numbers(loop, starts, backend):
    from concurrent.futures import ThreadPoolExecutor

    def runs(executor):
        return zd.simulate_many(
            loop,
            T,
            X0s=starts,
            params=[{"K_s": 1.4 + 0.05 * i} for i in range(len(starts))],
            executor=executor,
            chunksize=2,
            backend=backend,
            progress=False,
        )

    serial = runs(None)
    assert {r.info.method for r in serial} == {"adams"}  # the batch engine
    with ThreadPoolExecutor(2) as threads, ProcessPoolExecutor(2) as processes:
        others = [runs(2), runs(threads), runs(processes)]
    for other in others:
        for a, b in zip(serial, other, strict=True):
            np.testing.assert_array_equal(a.states, b.states)
            np.testing.assert_array_equal(a.outputs, b.outputs)
            assert a.outcome == b.outcome and a.info.method == b.info.method


def test_python_and_numba_kernels_agree_to_the_last_bit(loop, starts):
    for method in ("adams", "dopri5"):
        a, b = (
            zd.simulate_many(
                loop, T, X0s=starts[:2], method=method, backend=backend, progress=False
            )
            for backend in ("python", "numba")
        )
        for ra, rb in zip(a, b, strict=True):
            np.testing.assert_array_equal(ra.outputs, rb.outputs)


def test_lsoda_runs_equal_simulate_to_the_last_bit(loop, starts):
    runs = zd.simulate_many(loop, T, starts, method="LSODA", progress=False)
    for run, x0 in zip(runs, starts, strict=True):
        one = zd.simulate(loop, T, X0=x0)
        np.testing.assert_array_equal(run.outputs, one.outputs)
        assert run.info.method == one.info.method == "LSODA"


def test_changed_parameters_are_seen_by_every_entry_point(fj_linear):
    # a loop of its own, mutated after its first runs: the caches are keyed by
    # content, so every entry point then runs the new value
    ctrl = zd.zd_controller(fj_linear, 10)
    mine = zd.closed_loop(fj_linear, ctrl, zd.reference("pi*sin(t)/4 + pi/4", 4))
    x0 = {"x1": 0.2}
    before = zd.simulate(mine, T, X0=x0, method="dopri5")
    zd.simulate_many(mine, T, [x0], method="dopri5", progress=False)
    zd.monte_carlo(mine, T, [x0], method="dopri5")
    mine.params["K_s"] = 5.0
    after = zd.simulate(mine, T, X0=x0, method="dopri5")
    assert not np.allclose(before.outputs, after.outputs)
    [many] = zd.simulate_many(mine, T, [x0], method="dopri5", progress=False)
    np.testing.assert_array_equal(many.outputs, after.outputs)
    df = zd.monte_carlo(mine, T, [x0], method="dopri5", keep=1)
    np.testing.assert_array_equal(df.attrs["trajectories"][0].outputs, after.outputs)
