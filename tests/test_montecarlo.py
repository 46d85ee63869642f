"""monte_carlo: one row per run, metrics as tracking_metrics, bounded memory."""

import tracemalloc
import warnings
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

import zdcontrol as zd

T4 = np.linspace(0, 10, 1001)


@pytest.fixture(scope="module")
def fig4():
    plant = zd.plants.flexible_joint()
    return zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )


def test_rows_match_per_run_metrics(fig4):
    P = zd.uncertain_params(fig4, 5, names=["K_s", "J_l", "m"], seed=5)
    df = zd.monte_carlo(fig4, T4, params=P, t_transient=5.0, tol=1e-2)
    assert list(df["run"]) == list(range(5))
    assert list(df.columns[:4]) == ["run", "K_s", "J_l", "m"]
    for i, row in df.iterrows():
        # the second method: zd.simulate of the run, then tracking_metrics
        resp = zd.simulate(fig4, T4, params=dict(P.iloc[i]), backend="compiled")
        m = zd.tracking_metrics(resp, t_transient=5.0, tol=1e-2)
        assert row["status"] == "ok" and row["t_stop"] == 10.0
        assert row["iae"] == pytest.approx(m.iae, rel=1e-5)
        assert row["ise"] == pytest.approx(m.ise, rel=1e-5)
        assert row["max_error"] == pytest.approx(m.max_error, rel=1e-4)
        assert row["peak_u"] == pytest.approx(m.peak_u, rel=1e-6)
        assert row["convergence_time"] == pytest.approx(m.settling_time)


def test_kept_trajectories_and_initial_state_columns(fig4):
    X0 = np.random.default_rng(3).uniform(-1, 1, (7, 4))
    df = zd.monte_carlo(fig4, T4, initial_states=X0, keep=3, chunksize=2)
    kept = df.attrs["trajectories"]
    assert len(kept) == 3
    assert [c for c in df.columns if c.endswith("(0)")] == [
        "plant_x1(0)",
        "plant_x2(0)",
        "plant_x3(0)",
        "plant_x4(0)",
    ]
    np.testing.assert_array_equal(df[["plant_x1(0)", "plant_x3(0)"]], X0[:, [0, 2]])
    for i, resp in enumerate(kept):
        assert resp.outcome.status == "ok"
        np.testing.assert_array_equal(resp.states[:, 0], X0[i])
        m = zd.tracking_metrics(resp, t_transient=5.0)
        assert df["iae"][i] == pytest.approx(m.iae, rel=1e-12)
    # a DataFrame of named initial states gives the same table
    named = pd.DataFrame(
        {"x1": X0[:, 0], "x2": X0[:, 1], "x3": X0[:, 2], "x4": X0[:, 3]}
    )
    again = zd.monte_carlo(fig4, T4, initial_states=named, chunksize=5)
    pd.testing.assert_series_equal(again["iae"], df["iae"])


def test_failures_are_rows(fig4):
    P = [{}, {"K_s": 0.5}, {}, {"K_s": 0.5}]
    df = zd.monte_carlo(fig4, T4, params=P, divergence_bound=1e3, chunksize=3)
    assert list(df["status"]) == ["ok", "diverged", "ok", "diverged"]
    assert list(df["K_s"]) == [1.61, 0.5, 1.61, 0.5]
    bad = df[df["status"] == "diverged"]
    assert np.all((bad["t_stop"] > 1.0) & (bad["t_stop"] < 5.0))
    assert bad["iae"].isna().all() and bad["message"].str.contains("bound").all()
    assert df.loc[df["status"] == "ok", "iae"].notna().all()


def test_singular_rows_with_their_time():
    plant = zd.plants.flexible_joint(output="nonlinear")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(plant, [5, 5])
    loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    T = np.linspace(0, 5, 501)
    starts = [{"x1": 0.3, "x3": 0.3}, {"x1": 0.5}, {"x1": 0.1, "x3": 0.4}]
    df = zd.monte_carlo(loop, T, initial_states=starts, keep=3)
    expected = []
    for x0 in starts:
        try:
            zd.simulate(loop, T, X0=x0, backend="compiled")
            expected.append(("ok", 5.0))
        except zd.SingularityError as exc:
            expected.append(("singular", exc.t))
    assert list(df["status"]) == [s for s, _ in expected]
    np.testing.assert_allclose(df["t_stop"], [t for _, t in expected], atol=1e-5)
    # a kept failed run stops at its last finite sample
    third = df.attrs["trajectories"][2]
    assert third.outcome.status == "singular" and third.time[-1] <= df["t_stop"][2]


def test_chunk_size_does_not_change_the_table(fig4):
    P = zd.uncertain_params(fig4, 9, names=["K_s"], seed=8)
    a = zd.monte_carlo(fig4, T4, params=P, chunksize=1)
    b = zd.monte_carlo(fig4, T4, params=P, chunksize=4, threads=1)
    pd.testing.assert_frame_equal(a, b)


def test_uncertain_params_seeded_and_bounded(fig4):
    a = zd.uncertain_params(fig4, 4000, spread=0.2, seed=1)
    b = zd.uncertain_params(fig4, 4000, spread=0.2, seed=1)
    c = zd.uncertain_params(fig4, 4000, spread=0.2, seed=2)
    pd.testing.assert_frame_equal(a, b)
    assert not a.equals(c)
    nominal = zd.plants.TABLE1
    for name in a.columns:
        lo, hi = sorted((0.8 * nominal[name], 1.2 * nominal[name]))
        assert a[name].between(lo, hi).all()
        # uniform on [0.8, 1.2] p: mean p, std 0.4 p / sqrt(12)
        ratio = a[name] / nominal[name]
        assert ratio.mean() == pytest.approx(1.0, abs=0.01)
        assert ratio.std() == pytest.approx(0.4 / np.sqrt(12), rel=0.05)


def test_peak_memory_is_bounded_by_the_chunk(fig4):
    T = np.linspace(0, 1, 2001)

    def peak(nruns, chunksize):
        X0 = np.random.default_rng(0).uniform(-0.5, 0.5, (nruns, 4))
        tracemalloc.start()
        # one thread: one chunk in memory at a time (k threads hold k chunks)
        zd.monte_carlo(fig4, T, initial_states=X0, chunksize=chunksize, threads=1)
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        return top

    small, large = peak(100, 100), peak(800, 100)
    bigger_chunk = peak(800, 800)
    # 8 x the runs at the same chunk size: far less than 8 x the memory
    assert large < 2.0 * small
    # the chunk's samples (800 runs x 2 signals x 2001 samples x 8 bytes) do show
    assert bigger_chunk > large + 0.5 * 800 * 2 * 2001 * 8


def test_executor_chunks_equal_the_serial_table(fig4):
    P = zd.uncertain_params(fig4, 12, names=["K_s", "m"], seed=4)
    serial = zd.monte_carlo(fig4, T4, params=P, chunksize=12)
    with ThreadPoolExecutor(2) as pool:
        pooled = zd.monte_carlo(fig4, T4, params=P, chunksize=5, executor=pool)
    pd.testing.assert_frame_equal(pooled, serial)


def test_a_process_pool_after_a_batch_kernel_ran_here(fig4):
    # the kernels ran in this process on threads (no OpenMP runtime), so a
    # forked pool's workers run them too and give the serial table
    X0 = np.random.default_rng(5).uniform(-0.5, 0.5, (6, 4))
    serial = zd.monte_carlo(fig4, T4, X0, backend="numba", threads=2)
    with ProcessPoolExecutor(2) as pool:
        pooled = zd.monte_carlo(
            fig4, T4, X0, backend="numba", executor=pool, chunksize=2
        )
    pd.testing.assert_frame_equal(pooled, serial)
