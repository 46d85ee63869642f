"""Bad inputs of the engine (run_batch), monte_carlo and uncertain_params.

Each case is (callable, ZDControlError subclass, message fragment); the run
arguments go through the one run plan, so they get the messages of
``zd.simulate`` (tests/test_bad_inputs_simulate.py, test_entry_points.py).
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.sim.engine import run_batch

PLANT = zd.plants.flexible_joint()
LOOP = zd.closed_loop(
    PLANT, zd.zd_controller(PLANT, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
)
T = np.linspace(0, 1, 11)
X0 = np.zeros((2, 4))


def run(**kw):
    args = {"timepts": T, "initial_states": X0, "backend": "python", **kw}
    return lambda: run_batch(LOOP, **args)


def mc(**kw):
    return lambda: zd.monte_carlo(LOOP, T, backend="python", **kw)


CASES = [
    # the engine
    (lambda: run_batch("loop", T, X0), zd.ArgumentTypeError, "python-control system"),
    (run(method="RK99"), zd.ArgumentError, "method"),
    (run(rtol=0.0), zd.ArgumentError, "rtol"),
    (run(atol=float("nan")), zd.ArgumentError, "atol"),
    (run(divergence_bound=-1.0), zd.ArgumentError, "divergence_bound"),
    (run(max_steps=0), zd.ArgumentError, "max_steps"),
    (run(max_steps=2.5), zd.ArgumentTypeError, "max_steps"),
    (run(threads=0), zd.ArgumentError, "threads"),
    (run(threads=2, executor=2), zd.ArgumentError, "threads applies"),
    (run(timepts=[0.0, 1.0, 0.5]), zd.ArgumentError, "increasing"),
    (run(timepts=[0.0]), zd.ArgumentError, "at least 2"),
    (run(initial_states=np.zeros((2, 3))), zd.ArgumentError, "has shape (3,)"),
    (run(initial_states=[[np.nan, 0, 0, 0]]), zd.ArgumentError, "NaN"),
    (run(params=[{}, {}, {}]), zd.ArgumentError, "params has 3"),
    (run(params=[{"K_s": np.inf}, {}]), zd.ArgumentError, "K_s"),
    (run(outputs=["q"]), zd.ArgumentError, "unknown output 'q'"),
    (run(outputs="e"), zd.ArgumentTypeError, "list of output names"),
    (run(store_states=1), zd.ArgumentTypeError, "store_states"),
    (run(params={"K_q": 1.0}), zd.ArgumentError, "unknown parameter 'K_q'"),
    (run(params=3.0), zd.ArgumentTypeError, "list of dicts"),
    (run(executor="4"), zd.ArgumentTypeError, "executor must be"),
    # monte_carlo
    (mc(keep=-1), zd.ArgumentError, "keep"),
    (mc(keep=1.5), zd.ArgumentTypeError, "keep"),
    (mc(chunksize=0), zd.ArgumentError, "chunksize"),
    (mc(chunksize="big"), zd.ArgumentTypeError, "chunksize"),
    (mc(executor="cluster"), zd.ArgumentTypeError, "executor must be"),
    (mc(executor=ThreadPoolExecutor(1), threads=2), zd.ArgumentError, "threads"),
    (mc(params={"K_s": float("nan")}), zd.ArgumentError, "K_s"),
    (mc(params={"Ks": 1.0}), zd.ArgumentError, "unknown parameter 'Ks'"),
    (
        mc(params=[{}, {}], initial_states=[None] * 3),
        zd.ArgumentError,
        "one of each per run",
    ),
    (mc(params=[]), zd.ArgumentError, "params is empty"),
    (mc(params=5), zd.ArgumentTypeError, "one per run"),
    (mc(initial_states=np.zeros((2, 5))), zd.ArgumentError, "4 states"),
    (mc(initial_states=[{"x9": 1.0}]), zd.ArgumentError, "unknown state 'x9'"),
    (mc(initial_states=np.full((2, 4), np.nan)), zd.ArgumentError, "NaN"),
    (mc(error="err"), zd.ArgumentError, "unknown output 'err'"),
    (mc(tol=0.0), zd.ArgumentError, "tol"),
    (mc(t_transient=20.0), zd.ArgumentError, "t_transient"),
    (mc(method="euler"), zd.ArgumentError, "method"),
    (lambda: zd.uncertain_params(LOOP, 0), zd.ArgumentError, "n"),
    (lambda: zd.uncertain_params(LOOP, 5, spread=1.5), zd.ArgumentError, "spread"),
    (
        lambda: zd.uncertain_params(LOOP, 5, names=["K_z"]),
        zd.ArgumentError,
        "unknown name 'K_z'",
    ),
    (lambda: zd.uncertain_params(LOOP, 5, seed=-1), zd.ArgumentError, "seed"),
    (
        lambda: zd.uncertain_params(LOOP, 5, names="K_s"),
        zd.ArgumentTypeError,
        "list of parameter names",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), CASES)
def test_bad_input(call, exc, fragment):
    assert issubclass(exc, zd.ZDControlError)
    with pytest.raises(exc) as info:
        call()
    assert fragment in str(info.value)
