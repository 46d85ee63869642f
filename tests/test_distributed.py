"""Sweeps on a dask LocalCluster (2 worker processes): identical to serial.

The expected values are the serial runs of the same calls (every executor
must give their arrays to the last bit).
"""

import os
from contextlib import contextmanager

import distributed
import numpy as np
import pandas as pd
import pytest

import zdcontrol as zd
from zdcontrol.sim.backends.base import Backend
from zdcontrol.sim.engine import run_batch
from zdcontrol.sim.execute import chunk_of, execute
from zdcontrol.sim.plan import make_plan

T = np.linspace(0, 5, 501)


@pytest.fixture(scope="module")
def fig4():
    plant = zd.plants.flexible_joint()
    return zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )


@contextmanager
def _local_client(n_workers: int):
    """A Client on a local cluster of single-threaded worker processes."""
    with (
        distributed.LocalCluster(
            n_workers=n_workers,
            processes=True,
            threads_per_worker=1,
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def client(fig4):
    # compiled here once: the workers load numba's disk cache
    zd.simulate(fig4, T[:3], backend="numba", method="auto")
    with _local_client(2) as c:
        yield c


def test_monte_carlo_on_client_equals_serial(fig4, client):
    P = zd.uncertain_params(fig4, 40, names=["K_s", "J_l"], seed=9)
    P.loc[3, "K_s"] = 0.5  # one diverging run: a row like the others
    df = zd.monte_carlo(
        fig4,
        T,
        params=P,
        executor=client,
        chunksize=7,
        keep=2,
        divergence_bound=1e3,
        progress=False,
    )
    serial = zd.monte_carlo(
        fig4, T, params=P, chunksize=40, keep=2, divergence_bound=1e3
    )
    pd.testing.assert_frame_equal(df, serial)
    assert df["status"][3] == "diverged" and (df["status"] == "ok").sum() == 39
    for a, b in zip(
        df.attrs["trajectories"], serial.attrs["trajectories"], strict=True
    ):
        np.testing.assert_array_equal(a.states, b.states)


def test_run_batch_on_client_equals_serial_with_progress(fig4, client):
    X0 = np.random.default_rng(12).uniform(-1, 1, (15, 4))
    on_client = run_batch(fig4, T, X0, executor=client, chunksize=4)
    serial = run_batch(fig4, T, X0)
    assert on_client.status == serial.status == ["ok"] * 15
    np.testing.assert_array_equal(on_client.states, serial.states)
    np.testing.assert_array_equal(on_client.outputs, serial.outputs)


class _Where(Backend):
    """A backend that reports where it ran (the worker and its copy)."""

    name = "where"
    output_labels = ()

    def run(self, chunk):
        return (os.getpid(), id(self))


def test_backend_goes_to_each_worker_once(fig4, client):
    # every task sees its worker's one copy of the backend (same process, same
    # object), not a copy shipped with the task
    plan = make_plan(fig4, T, initial_states=np.zeros((12, 4)), many=True)
    parts = [chunk_of(plan, i, i + 1) for i in range(12)]
    where = execute(_Where(), parts, client)
    assert len(where) == 12
    assert len(set(where)) == len({pid for pid, _ in where}) <= 2


@pytest.mark.parametrize("backend", ["numba", "python"])
def test_simulate_many_on_a_client_equals_serial(fig4, client, backend):
    """The public entry point: a dask Client as the executor, every backend."""
    starts = [{"x1": 0.1 * k} for k in range(6)]
    kw = {"initial_states": starts, "backend": backend, "progress": False}
    runs = zd.simulate_many(fig4, T, executor=client, chunksize=2, **kw)
    serial = zd.simulate_many(fig4, T, **kw)
    assert [r.outcome.status for r in runs] == ["ok"] * 6
    assert {r.info.backend for r in runs} == {backend}
    for a, b in zip(runs, serial, strict=True):
        np.testing.assert_array_equal(a.states, b.states)
    # the scipy methods go to the cluster too, and give simulate's numbers
    [rk] = zd.simulate_many(fig4, T, [starts[1]], executor=client, method="RK45")
    alone = zd.simulate(fig4, T, initial_state=starts[1], method="RK45")
    np.testing.assert_array_equal(rk.outputs, alone.outputs)


def test_zero_runs_and_a_closed_client_are_refused(fig4):
    with distributed.Client(
        distributed.LocalCluster(
            n_workers=1, processes=False, threads_per_worker=1, dashboard_address=":0"
        )
    ) as c:
        with pytest.raises(zd.ArgumentError, match="initial_states is empty"):
            zd.simulate_many(fig4, T, [], executor=c, combine=True)
        c.close()
        with pytest.raises(zd.ArgumentError, match="Client is closed"):
            zd.simulate_many(fig4, T, [None], executor=c)


def test_ctrl_c_on_a_client_cancels_and_raises_once(fig4, client, monkeypatch, capfd):
    # as on a process pool (test_simulate_many): SIGINT inside a finalizer when
    # the first chunk is back stops the sweep with one KeyboardInterrupt
    import signal
    import weakref

    from zdcontrol.sim import execute as execute_module

    class Finalized:
        pass

    seen = []

    def update(self, n):
        seen.append(n)
        if len(seen) == 1:
            obj = Finalized()
            weakref.finalize(obj, os.kill, os.getpid(), signal.SIGINT)
            del obj

    monkeypatch.setattr(execute_module.Progress, "update", update)
    starts = [{"x1": 0.001 * k} for k in range(60)]
    with pytest.raises(KeyboardInterrupt):
        zd.simulate_many(
            fig4, T, starts, executor=client, chunksize=1, backend="python"
        )
    assert 1 <= len(seen) < 60
    err = capfd.readouterr().err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.fixture(scope="module")
def fresh_client():
    """A worker process where nothing has run numba (both backends share it)."""
    with _local_client(1) as c:
        yield c


@pytest.mark.parametrize("backend", ["python", "control"])
def test_a_backend_other_than_numba_never_runs_numba_on_a_client(
    fig4, fresh_client, backend
):
    # numba is imported in the worker only if something runs it; the check
    # before the runs also catches the other backend's runs in the same worker
    def numba_loaded() -> bool:  # nested: pickled by value, not by this module
        import sys

        return "numba" in sys.modules

    c = fresh_client
    starts = [{"x1": 0.1 * k} for k in range(3)]
    kw = {"initial_states": starts, "backend": backend, "progress": False}
    assert set(c.run(numba_loaded).values()) == {False}
    runs = zd.simulate_many(fig4, T[:51], executor=c, **kw)
    table = zd.monte_carlo(fig4, T[:51], executor=c, **kw)
    assert set(c.run(numba_loaded).values()) == {False}
    serial = zd.simulate_many(fig4, T[:51], **kw)
    assert {r.info.backend for r in runs} == {backend}
    for a, b in zip(runs, serial, strict=True):
        np.testing.assert_array_equal(a.outputs, b.outputs)
    pd.testing.assert_frame_equal(table, zd.monte_carlo(fig4, T[:51], **kw))
