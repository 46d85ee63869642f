"""``max_steps`` bounds the whole run, on every backend and method (issue 22).

ODEPACK's own limit (``mxstep``) bounds one sample interval, the other
integrators count every step of the run: the same limit must end a run that
needs more steps with the same outcome whichever path integrates it (the
fused LSODA used to finish "ok" where the python-control backend stopped).
A reference pole is still named on every path with the default limit
(tests/test_failure_causes.py).
"""

import functools

import numpy as np
import pytest

import zdcontrol as zd

PLANT = zd.plants.flexible_joint()
LOOP = zd.closed_loop(
    PLANT, zd.zd_controller(PLANT, 10), zd.reference("pi*sin(t)/4 + pi/4", 4)
)
T = np.linspace(0.0, 4.0, 41)
LIMIT = 150  # steps: too few for 4 s at rtol 1e-9 on every method

#: Every backend with the methods it takes ("adams" and "auto" are the fused
#: backends' own; numba runs the python kernels compiled, so its "dopri5",
#: bitwise the python one's in test_conformance, is left out to spare a
#: compilation).
PATHS = [
    *[("control", m) for m in ("LSODA", "RK45", "RK23", "DOP853", "Radau", "BDF")],
    *[("python", m) for m in ("LSODA", "RK45", "Radau", "adams", "dopri5", "auto")],
    *[("numba", m) for m in ("LSODA", "RK45", "adams", "auto")],
]


@functools.cache
def _run(backend, method, max_steps=LIMIT):
    return zd.simulate(
        LOOP,
        T,
        backend=backend,
        method=method,
        max_steps=max_steps,
        on_failure="return",
        rtol=1e-9,
        atol=1e-11,
    )


@pytest.mark.parametrize(("backend", "method"), PATHS)
def test_a_run_over_the_step_limit_stops_on_every_path(backend, method):
    resp = _run(backend, method)
    assert resp.outcome.status == "solver failure"
    assert f"the step limit ({LIMIT} steps) was reached" in resp.outcome.message
    assert isinstance(resp.outcome.error, zd.SimulationError)
    # it stops inside the horizon, with the finite samples before the stop
    assert 0.0 < resp.outcome.t_stop < T[-1]
    assert resp.time[-1] <= resp.outcome.t_stop
    assert np.all(np.isfinite(resp.outputs))


@pytest.mark.parametrize("method", ["LSODA", "RK45", "adams", "auto"])
def test_numba_stops_where_python_does(method):
    # the same generated functions, compiled or not: the same steps
    python, numba = _run("python", method), _run("numba", method)
    assert numba.outcome.t_stop == pytest.approx(python.outcome.t_stop, rel=1e-12)
    assert numba.outcome.message == python.outcome.message


@pytest.mark.parametrize("method", ["LSODA", "RK45", "Radau"])
def test_control_stops_where_the_fused_backend_does(method):
    fused, control = _run("python", method), _run("control", method)
    if method == "RK45":
        # an explicit method takes the same steps through the one driver
        assert control.outcome.t_stop == pytest.approx(fused.outcome.t_stop)
    else:
        # python-control's blocks have no Jacobian (the implicit methods
        # difference it), and the fused LSODA integrates the interval in
        # which it passes the limit again from its sample: near, not equal
        assert control.outcome.t_stop == pytest.approx(fused.outcome.t_stop, rel=0.1)


@pytest.mark.parametrize(
    ("backend", "method"),
    [("control", "LSODA"), ("python", "LSODA"), ("python", "auto")],
)
def test_a_generous_limit_changes_nothing(backend, method):
    free = _run(backend, method, 100_000)
    capped = _run(backend, method, 5_000)
    assert free.outcome.ok and capped.outcome.ok
    np.testing.assert_array_equal(free.outputs, capped.outputs)
