"""Threads against serial, on every backend: no run sees another's state.

Runs with different parameters, and runs that go singular, are made at the
same time from several threads on one loop object; the expected values are
the same calls made one after the other (arrays equal to the last bit,
outcomes equal).
"""

import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import zdcontrol as zd

BACKENDS = ["control", "python", "numba"]
T = np.linspace(0, 1, 51)


@pytest.fixture(scope="module")
def fig3(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    return zd.closed_loop(fj_linear, ctrl, zd.reference("pi*sin(t)/4 + pi/4", 4))


@pytest.fixture(scope="module")
def singular(fj_nonlinear):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(fj_nonlinear, [5, 5])
    return zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))


def calls(fig3, singular):
    """(loop, X0, params): mismatched plants, and starts on and off the DBZ set."""
    out = [(fig3, {"x1": 0.1 * k}, {"K_s": 1.2 + 0.1 * k}) for k in range(4)]
    out += [(singular, {"x1": 0.3, "x3": 0.3}, None), (singular, {"x1": 0.5}, None)]
    return out * 2


def same(a, b):
    assert a.outcome.status == b.outcome.status
    assert a.outcome.t_stop == b.outcome.t_stop
    assert str(a.outcome.error) == str(b.outcome.error)
    np.testing.assert_array_equal(a.time, b.time)
    np.testing.assert_array_equal(a.states, b.states)
    np.testing.assert_array_equal(a.outputs, b.outputs)


@pytest.mark.parametrize("backend", BACKENDS)
def test_simulate_from_threads_equals_serial(fig3, singular, backend):
    backend = backend
    work = calls(fig3, singular)

    def one(args):
        loop, x0, params = args
        return zd.simulate(
            loop, T, X0=x0, params=params, backend=backend, on_failure="return"
        )

    serial = [one(args) for args in work]
    assert {r.outcome.status for r in serial} == {"ok", "singular"}
    with ThreadPoolExecutor(4) as pool:
        threaded = list(pool.map(one, work))
    for a, b in zip(serial, threaded, strict=True):
        same(a, b)


@pytest.mark.parametrize("backend", BACKENDS)
def test_simulate_many_on_threads_equals_serial(fig3, singular, backend):
    backend = backend
    method = "LSODA" if backend == "control" else "auto"
    for loop, starts in (
        (fig3, [{"x1": 0.1 * k} for k in range(6)]),
        (singular, [{"x1": 0.3, "x3": 0.3}, {"x1": 0.5}] * 3),
    ):
        kw = {
            "initial_states": starts,
            "params": [{"K_s": 1.3 + 0.05 * k} for k in range(6)],
            "backend": backend,
            "method": method if loop is fig3 else "LSODA",
            "on_failure": "return",
            "progress": False,
        }
        serial = zd.simulate_many(loop, T, **kw)
        with ThreadPoolExecutor(3) as pool:
            threaded = zd.simulate_many(loop, T, executor=pool, chunksize=1, **kw)
        for a, b in zip(serial, threaded, strict=True):
            same(a, b)


def test_blocks_keep_no_state_of_a_run(fig3, singular):
    # python-control's parameters and a block's pending singularity belong to
    # the run's private copy: the loop's own blocks are untouched
    zd.simulate(fig3, T, params={"K_s": 9.0}, backend="control")
    zd.simulate(
        singular, T, X0={"x1": 0.3, "x3": 0.3}, backend="control", on_failure="return"
    )
    for loop in (fig3, singular):
        for block in loop.syslist:
            assert getattr(block, "singularity", None) is None
            assert block._current_params.get("K_s", 1.61) == 1.61
