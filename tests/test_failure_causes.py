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
