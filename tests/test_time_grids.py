"""Extreme time grids: refused up front or stopped at the step limit, on every
backend and entry point, never a hang (each case runs under a time limit)."""

import signal

import pytest

import zdcontrol as zd
from zdcontrol.sim.engine import run_batch

PLANT = zd.plants.flexible_joint()
LOOP = zd.closed_loop(
    PLANT, zd.zd_controller(PLANT, 10), zd.reference("pi*sin(t)/4 + pi/4", 4)
)
BACKENDS = ["control", "python", "numba"]
LIMIT = 60  # seconds: a hang fails the test instead of stalling the suite


@pytest.fixture(autouse=True)
def time_limit():
    def expired(signum, frame):
        raise TimeoutError(f"the run did not return within {LIMIT} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(LIMIT)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, old)


def _entry(entry, backend, grid, **kw):
    if entry == "simulate":
        return zd.simulate(LOOP, grid, backend=backend, on_failure="return", **kw)
    if entry == "simulate_many":
        [resp] = zd.simulate_many(
            LOOP, grid, [None], backend=backend, on_failure="return", **kw
        )
        return resp
    return run_batch(LOOP, grid, [None], backend=backend, **kw)


#: Every entry point with every backend it takes (the engine runs fused loops only).
ENTRY_BACKENDS = [
    (entry, backend)
    for entry in ("simulate", "simulate_many", "run_batch")
    for backend in BACKENDS
    if not (entry == "run_batch" and backend == "control")
]


@pytest.mark.parametrize(("entry", "backend"), ENTRY_BACKENDS)
@pytest.mark.parametrize(
    ("grid", "shortest"),
    [([0.0, 1e-300], "1e-100"), ([1.0, 1.0 + 2.0**-52], "8.88178e-16")],
)
def test_intervals_below_the_solvers_reach_are_refused(entry, backend, grid, shortest):
    with pytest.raises(
        zd.ArgumentError, match="shorter than the solvers can step"
    ) as e:
        _entry(entry, backend, grid)
    assert f"({shortest}:" in str(e.value)


@pytest.mark.parametrize("entry", ["simulate", "simulate_many"])
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("grid", [[0.0, 1e9, 2e9], [0.0, 1e300]])
def test_huge_horizons_stop_at_the_step_limit(entry, backend, grid):
    method = "LSODA" if backend == "control" else "auto"
    resp = _entry(entry, backend, grid, method=method, max_steps=500)
    assert resp.outcome.status == "solver failure"
    assert "step limit (500 steps)" in resp.outcome.message
    # the run stopped early in the horizon, with the samples before it
    assert resp.outcome.t_stop < 1e6 and resp.time.size >= 1


def test_first_step_beyond_the_horizon_is_refused():
    for backend in ("control", "python"):
        with pytest.raises(zd.ArgumentError, match="longer than the horizon 1"):
            zd.simulate(
                LOOP, [0, 1], backend=backend, solver_kwargs={"first_step": 10.0}
            )
