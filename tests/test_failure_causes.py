"""A failed run's message names its cause (issue 22).

A reference with a pole (tan(t) through t = pi/2, 1/(t - 1) through t = 1)
makes any law grow without bound: the error says so and names the pole,
on every backend, instead of blaming the gains or the divisor. Runs that
fail for other reasons keep their own message. The poles are where the
paths have them by hand (pi/2 for tan, 1 for 1/(t - 1)).
"""

import math
import warnings

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim.failures import reference_pole
from zdcontrol.sim.signature import signature_of

T = np.linspace(0, 3, 301)
PEND = zd.plants.pendulum()


def _loop(path, plant=PEND, ctrl=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ctrl = ctrl or zd.zd_controller(plant, [2, 3])
        return zd.closed_loop(plant, ctrl, zd.reference(path, 2))


@pytest.mark.parametrize("backend", ["control", "python"])
@pytest.mark.parametrize("path, pole", [("tan(t)", math.pi / 2), ("1/(t - 1)", 1.0)])
def test_a_pole_of_the_reference_is_named(backend, path, pole):
    with pytest.raises(zd.DivergenceError) as info:
        zd.simulate(_loop(path), T, backend=backend)
    message = str(info.value)
    assert f"its path {zd.reference(path, 0).path} has a pole at t = " in message
    assert "end timepts before the pole" in message
    assert info.value.t == pytest.approx(pole, abs=1e-3)
    resp = zd.simulate(_loop(path), T, backend=backend, on_failure="return")
    assert resp.outcome.status == "diverged"


def test_a_guarded_law_at_a_pole_does_not_blame_the_divisor():
    # Case II (y = x1^2 + x3^2): the command limit trips at the pole of the
    # path; the cause is the path, not the divisor L_G L_f h
    plant = zd.plants.flexible_joint(output="nonlinear")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(plant, [5, 5])
    loop = _loop("0.5 + 0.1*tan(t)", plant, ctrl)
    with pytest.raises(zd.DivergenceError) as info:
        zd.simulate(loop, T, initial_state={"x1": 0.7, "x3": 0.1}, backend="control")
    message = str(info.value)
    assert "has a pole at t = 1.5706" in message
    assert info.value.t == pytest.approx(math.pi / 2, abs=1e-3)
    assert "zgd_controller" not in message and "DBZ" not in message


def test_a_run_failing_for_another_reason_keeps_its_message():
    # x1' = x1^3 escapes in finite time (t = 1/2 from x1 = 1) whatever the
    # reference: the runaway message, no pole
    plant = zd.AffineSystem(["x1", "x2"], ["x1**3", "0"], ["0", "1"], "x2")
    loop = _loop("sin(t)", plant, zd.zd_controller(plant, [1]))
    with pytest.raises(zd.DivergenceError) as info:
        zd.simulate(loop, T, initial_state=[1.0, 0.0], backend="control")
    assert "grew without bound" in str(info.value)
    assert "pole" not in str(info.value).split("(a pole")[0]
    assert info.value.t == pytest.approx(0.5, abs=1e-3)


def test_a_model_leaving_its_domain_says_so():
    plant = zd.AffineSystem(["x"], ["-sqrt(x)"], ["1"], "x")
    loop = zd.closed_loop(plant, zd.zd_controller(plant, [1]), zd.reference("1 - t", 1))
    with pytest.raises(zd.SimulationError, match="left the region where its model"):
        zd.simulate(loop, T, initial_state=[1.0], backend="python")


def test_reference_pole_only_at_a_pole():
    sig = signature_of(zd.reference("tan(t)", 2))
    assert "tan(t) has a pole at t = 1.5707" in reference_pole(sig.references, 1.5707)
    for t in (0.0, 1.0, 1.5, 3.0, math.nan):
        assert reference_pole(sig.references, t) is None
    fast = signature_of(zd.reference("exp(5*t)", 2))  # grows, has no pole
    assert reference_pole(fast.references, 10.0) is None


def test_a_nan_tolerance_names_the_fix():
    with pytest.raises(zd.ArgumentError, match=r"got nan .*pass a finite number > 0"):
        zd.simulate(_loop("sin(t)"), T, rtol=math.nan)


# x2' = -1 - sqrt(x2) from x2 = 1 reaches 0 (and leaves the domain of sqrt)
# at t = 2 - 2 ln 2 (by hand: dt = dx2 / (1 + sqrt(x2)) from 0 to 1); the
# ZD law of y = x1 has no square root, so the plant's update is the culprit
DOMAIN_EXIT = 2.0 - 2.0 * math.log(2.0)


def _domain_loops():
    plant = zd.AffineSystem(["x1", "x2"], ["-x1", "-1 - sqrt(x2)"], ["1", "0"], "x1")
    in_plant = zd.closed_loop(
        plant, zd.zd_controller(plant, [2]), zd.reference("sin(t)", 1)
    )
    # a log in the plant's drift of y = x1's second derivative goes into the
    # ZD law: the controller's output u is the first to be NaN (x1 < 0)
    logged = zd.AffineSystem(["x1", "x2"], ["x2", "-log(x1)"], ["0", "1"], "x1")
    in_ctrl = zd.closed_loop(
        logged, zd.zd_controller(logged, [2, 3]), zd.reference("1 - t", 2)
    )
    return in_plant, in_ctrl


IN_PLANT, IN_CTRL = _domain_loops()


@pytest.mark.parametrize("backend", ["control", "python", "numba"])
def test_a_nan_in_a_block_names_the_block_on_every_backend(backend):
    with pytest.raises(zd.SimulationError) as info:
        zd.simulate(
            IN_PLANT, T, initial_state=[0.0, 1.0], backend=backend, method="RK45"
        )
    message = str(info.value)
    assert "non-finite state derivative d(x2)/dt of block 'plant' at t = " in message
    assert "the update function of block 'plant' gives d(x2)/dt = " in message
    assert "sqrt(x2)" in message and "which is nan there" in message
    assert "(x = [" in message and "check the initial state" in message
    # the stop is where x2 crosses 0, within the step RK45 took across it
    assert info.value.t == pytest.approx(DOMAIN_EXIT, abs=0.02)
    assert info.value.x[1] < 0 or info.value.t > DOMAIN_EXIT


@pytest.mark.parametrize("method", ["RK45", "LSODA"])
@pytest.mark.parametrize("backend", ["control", "python", "numba"])
def test_a_nan_in_the_controller_names_the_controller(backend, method):
    resp = zd.simulate(
        IN_CTRL,
        T,
        initial_state=[1.0, 0.0],
        backend=backend,
        method=method,
        on_failure="return",
    )
    assert resp.outcome.status == "solver failure"
    assert "non-finite output u of block 'zd'" in resp.outcome.message
    assert "log(x1), which is nan there" in resp.outcome.message
    # x1 follows 1 - t and leaves log's domain just after t = 1 (the
    # python-control blocks used to stop at t = 0, on the first pass of
    # python-control through the loop, before the plant's output reached
    # the controller)
    assert 1.0 < resp.outcome.t_stop < 1.2


def test_the_same_method_stops_at_the_same_time_on_every_backend():
    stops = {
        backend: zd.simulate(
            IN_CTRL,
            T,
            initial_state=[1.0, 0.0],
            backend=backend,
            method="RK45",
            on_failure="return",
        ).outcome
        for backend in ("control", "python", "numba")
    }
    t = stops["python"].t_stop
    assert stops["numba"].t_stop == t
    assert stops["control"].t_stop == pytest.approx(t, rel=1e-9)
    assert stops["numba"].message == stops["python"].message


def test_a_compiled_loop_names_the_block_and_the_pole_too():
    compiled = zd.compile_loop(IN_CTRL, backend="python")
    resp = compiled.simulate(T, [1.0, 0.0], method="RK45", on_failure="return")
    assert "non-finite output u of block 'zd'" in resp.outcome.message
    direct = zd.simulate(
        IN_CTRL, T, initial_state=[1.0, 0.0], backend="python", method="RK45",
        on_failure="return",
    )  # fmt: skip
    assert resp.outcome.message == direct.outcome.message
    pole = zd.compile_loop(_loop("1/(t - 1)"), backend="python")
    with pytest.raises(zd.DivergenceError, match=r"has a pole at t = "):
        pole.simulate(T, [0.0, 0.0])
