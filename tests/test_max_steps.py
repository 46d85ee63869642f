"""``max_steps`` bounds the whole run on every backend and method.

ODEPACK's ``mxstep`` bounds one sample interval, the other integrators count
every step: a run that needs more steps than the limit must end with the same
step-limit outcome whichever path integrates it (it used to finish "ok" on the
fused LSODA path and stop on the python-control one).
"""

import numpy as np
import pytest

import zdcontrol as zd

T = np.linspace(0.0, 4.0, 41)


@pytest.fixture(scope="module")
def loop():
    plant = zd.plants.flexible_joint()
    return zd.closed_loop(plant, zd.zd_controller(plant, 10), zd.reference("sin(t)", 4))


@pytest.mark.parametrize(
    ("backend", "method"),
    [("control", "LSODA"), ("python", "LSODA"), ("numba", "LSODA"), ("python", "RK45")],
)
def test_a_run_over_the_step_limit_stops_on_every_path(loop, backend, method):
    resp = zd.simulate(
        loop,
        T,
        backend=backend,
        method=method,
        rtol=1e-9,
        atol=1e-11,
        max_steps=60,
        on_failure="return",
    )
    assert resp.outcome.status == "solver failure"
    assert "the step limit (60 steps) was reached" in resp.outcome.message
    # 60 steps at rtol 1e-9 do not reach t = 1 (a sine period of the
    # reference needs more), so the run stops early, after at least one sample
    assert 0.0 < resp.outcome.t_stop < 1.0


@pytest.mark.parametrize(
    ("backend", "method"), [("python", "LSODA"), ("control", "LSODA")]
)
def test_a_generous_limit_changes_nothing(loop, backend, method):
    free = zd.simulate(loop, T, backend=backend, method=method, rtol=1e-9, atol=1e-11)
    capped = zd.simulate(
        loop,
        T,
        backend=backend,
        method=method,
        rtol=1e-9,
        atol=1e-11,
        max_steps=100_000,
    )
    np.testing.assert_array_equal(free.outputs, capped.outputs)
