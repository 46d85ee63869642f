"""Every entry point refuses, or honours, the same values the same way.

simulate, simulate_many, monte_carlo, the engine's run_batch, run_loop and
simulate_sampled all check their arguments with the one run plan; each bad
value below is given to every entry point that takes it, and each must raise
the same exception class with the same message fragment. Names are read by
name (a pandas Series of named initial states included) on every entry point.
"""

import numpy as np
import pandas as pd
import pytest

import zdcontrol as zd
from zdcontrol.digital import simulate_sampled
from zdcontrol.sim.engine import run_batch

PLANT = zd.plants.flexible_joint()
CTRL = zd.zd_controller(PLANT, 10)
REF = zd.reference("pi*sin(t)/4 + pi/4", 4)
LOOP = zd.closed_loop(PLANT, CTRL, REF)  # no inputs
T = np.linspace(0, 0.2, 5)
A, AT = zd.ArgumentError, zd.ArgumentTypeError


def _run(entry, timepts=T, state=None, params=None, **kw):
    """One run of ``entry`` with the given values (python backend)."""
    if entry == "simulate":
        return zd.simulate(
            LOOP, timepts, X0=state, params=params, backend="python", **kw
        )
    if entry == "run_loop":
        return zd.run_loop(LOOP, timepts, X0=state, backend="python", **kw)
    if entry == "simulate_sampled":
        return simulate_sampled(
            PLANT, CTRL, REF, 0.05, timepts, initial_state=state, params=params, **kw
        )
    states = None if state is None else [state]
    runs = [params] if params is not None else None
    if entry == "simulate_many":
        return zd.simulate_many(
            LOOP,
            timepts,
            states,
            runs,
            backend="python",
            progress=False,
            **kw,
        )
    if entry == "monte_carlo":
        return zd.monte_carlo(LOOP, timepts, states, runs, backend="python", **kw)
    return run_batch(LOOP, timepts, states, runs, backend="python", **kw)


EVERY = [
    "simulate",
    "run_loop",
    "simulate_sampled",
    "simulate_many",
    "monte_carlo",
    "run_batch",
]
LOOPS = ["simulate", "run_loop", "simulate_many", "monte_carlo", "run_batch"]
WITH_PARAMS = [
    "simulate",
    "simulate_sampled",
    "simulate_many",
    "monte_carlo",
    "run_batch",
]

BAD = [
    # (entry points, arguments, error, fragment)
    (EVERY, {"timepts": "0:10"}, AT, "timepts must be"),
    (EVERY, {"timepts": [0.0, True]}, AT, "not booleans"),
    (EVERY, {"timepts": np.array([False, True])}, AT, "not booleans"),
    (EVERY, {"timepts": ["0", "1"]}, AT, "timepts must be an array of real numbers"),
    (EVERY, {"timepts": [0.0, 2.0, 1.0]}, A, "strictly increasing"),
    (EVERY, {"state": {"x1": "0.1"}}, AT, "of 'x1' must be a real number"),
    (EVERY, {"state": {"x1": True}}, AT, "not a boolean"),
    (EVERY, {"state": [True, 0.0, 0.0, 0.0]}, AT, "not booleans"),
    (EVERY, {"state": {"x9": 1.0}}, A, "unknown state 'x9'"),
    (LOOPS, {"state": {"x1": 0.1, "plant_x1": 0.2}}, A, "twice"),
    (EVERY, {"state": np.zeros((2, 2))}, A, "has shape (2, 2)"),
    (EVERY, {"state": np.zeros(3)}, A, "has shape (3,)"),
    (EVERY, {"state": pd.Series({"x1": 0.1, "x1 ": 0.2})}, A, "unknown state"),
    (WITH_PARAMS, {"params": {"K_s": "1.6"}}, AT, "params['K_s'] must be"),
    (WITH_PARAMS, {"params": {"K_s": True}}, AT, "not a boolean"),
    (WITH_PARAMS, {"params": {"K_x": 1.0}}, A, "unknown parameter 'K_x'"),
    (LOOPS, {"inputs": 1.0}, A, "has no inputs"),
    (LOOPS, {"backend_": "gpu"}, TypeError, "backend_"),
    (LOOPS, {"method": "lsoda"}, A, "unknown method 'lsoda'"),
    (EVERY, {"rtol": "1e-6"}, AT, "rtol must be a real number"),
    (EVERY, {"rtol": True}, AT, "rtol must be a real number"),
    (EVERY, {"atol": float("nan")}, A, "atol must be a finite"),
    (LOOPS, {"divergence_bound": -1.0}, A, "divergence_bound must be"),
    (["simulate_many", "monte_carlo", "run_batch"], {"executor": 10**6}, A, "per core"),
    (["simulate_many", "monte_carlo", "run_batch"], {"executor": "2"}, AT, "executor"),
    (["simulate_many", "run_batch"], {"chunksize": 0}, A, "chunksize must be >= 1"),
]


def _cases():
    for entries, kw, error, fragment in BAD:
        for entry in entries:
            name = ",".join(f"{k}={v!r}"[:30] for k, v in kw.items())
            yield pytest.param(entry, kw, error, fragment, id=f"{entry}-{name}")


@pytest.mark.parametrize(("entry", "kw", "error", "fragment"), list(_cases()))
def test_the_same_refusal_everywhere(entry, kw, error, fragment):
    with pytest.raises(error) as info:
        _run(entry, **kw)
    if error is not TypeError:
        assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


def _first_state(entry, result):
    if entry == "monte_carlo":
        return result[["plant_x1(0)", "plant_x3(0)"]].to_numpy()[0]
    if entry == "run_batch":
        return result.states[0][[0, 2], 0]
    resp = result[0] if isinstance(result, list) else result
    return resp.states[[0, 2], 0]


@pytest.mark.parametrize("entry", EVERY)
def test_a_series_of_named_states_is_read_by_name(entry):
    # the labels are out of the states' order: read by name, not by position
    state = pd.Series({"x3": 0.2, "x1": 0.1})
    result = _run(entry, state=state)
    np.testing.assert_array_equal(_first_state(entry, result), [0.1, 0.2])


@pytest.mark.parametrize("entry", ["simulate_many", "monte_carlo", "run_batch"])
def test_run_tables_are_read_by_name(entry):
    frame = pd.DataFrame({"x3": [0.2, 0.0], "x1": [0.1, 0.3]})
    call = {
        "simulate_many": lambda **kw: zd.simulate_many(LOOP, T, progress=False, **kw),
        "monte_carlo": lambda **kw: zd.monte_carlo(LOOP, T, **kw),
        "run_batch": lambda **kw: run_batch(LOOP, T, **kw),
    }[entry]
    result = call(initial_states=frame, backend="python")
    assert _first_state(entry, result).tolist() == [0.1, 0.2]
    twice = pd.DataFrame([[0.1, 0.2]], columns=["x1", "x1"])
    with pytest.raises(A, match="more than once"):
        call(initial_states=twice, backend="python")
    with pytest.raises(A, match="twice"):
        call(initial_states=pd.DataFrame({"x1": [0.1], "plant_x1": [0.2]}))
    with pytest.raises(AT, match="must be a real number"):
        call(params=pd.DataFrame({"K_s": ["1.6"]}), backend="python")
    with pytest.raises(A, match="more than once"):
        call(params=pd.DataFrame([[1.6, 1.7]], columns=["K_s", "K_s"]))


@pytest.mark.parametrize("entry", ["simulate_many", "monte_carlo", "run_batch"])
def test_no_runs_is_refused_everywhere(entry):
    call = {
        "simulate_many": lambda: zd.simulate_many(LOOP, T, [], combine=True),
        "monte_carlo": lambda: zd.monte_carlo(LOOP, T, []),
        "run_batch": lambda: run_batch(LOOP, T, []),
    }[entry]
    with pytest.raises(A, match="initial_states is empty"):
        call()


@pytest.mark.parametrize("entry", ["simulate", "simulate_many", "monte_carlo"])
def test_not_a_loop_is_a_typed_error(entry):
    call = {
        "simulate": lambda: zd.simulate(PLANT, T),
        "simulate_many": lambda: zd.simulate_many("loop", T),
        "monte_carlo": lambda: zd.monte_carlo(42, T),
    }[entry]
    with pytest.raises(AT, match="python-control system"):
        call()
