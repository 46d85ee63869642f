"""Bad inputs of the batch engine, monte_carlo and the dask adapter.

Each case is (callable, ZDControlError subclass, message fragment).
"""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from zdcontrol.sim.backends.batch import param_matrix, run_batch
from zdcontrol.sim.backends.distributed import (
    run_on_client,
    simulate_on_client,
    simulate_runs,
)
from zdcontrol.sim.kernels.batch import batch_kernel

import zdcontrol as zd

pytest.importorskip("numba")

PLANT = zd.plants.flexible_joint()
LOOP = zd.closed_loop(
    PLANT, zd.zd_controller(PLANT, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
)
T = np.linspace(0, 1, 11)
X0 = np.zeros((2, 4))


def kernel():
    return batch_kernel(LOOP)


def run(**kw):
    args = {"timepts": T, "x0s": X0, "pvecs": kernel().compiled.param_vector()}
    args.update(kw)
    return lambda: run_batch(kernel(), **args)


def mc(**kw):
    return lambda: zd.monte_carlo(LOOP, T, **kw)


CASES = [
    # the batch engine
    (
        lambda: run_batch("kernel", T, X0, np.zeros(9)),
        zd.ArgumentTypeError,
        "BatchKernel",
    ),
    (lambda: batch_kernel("loop"), zd.ArgumentTypeError, "python-control system"),
    (run(method="RK99"), zd.ArgumentError, "method"),
    (run(rtol=0.0), zd.ArgumentError, "rtol"),
    (run(atol=float("nan")), zd.ArgumentError, "atol"),
    (run(divergence_bound=-1.0), zd.ArgumentError, "divergence_bound"),
    (run(max_steps=0), zd.ArgumentError, "max_steps"),
    (run(max_steps=2.5), zd.ArgumentTypeError, "max_steps"),
    (run(threads=0), zd.ArgumentError, "threads"),
    (run(threads=10_000), zd.ArgumentError, "NUMBA_NUM_THREADS"),
    (run(timepts=[0.0, 1.0, 0.5]), zd.ArgumentError, "increasing"),
    (run(timepts=[0.0]), zd.ArgumentError, ">= 2"),
    (run(x0s=np.zeros((2, 3))), zd.ArgumentError, "(nruns, 4)"),
    (run(x0s=[[np.nan, 0, 0, 0]]), zd.ArgumentError, "NaN"),
    (run(pvecs=np.zeros((3, 9))), zd.ArgumentError, "one per run"),
    (run(pvecs=np.full(9, np.inf)), zd.ArgumentError, "NaN or infinite"),
    (run(outputs=["q"]), zd.ArgumentError, "unknown output 'q'"),
    (run(outputs="e"), zd.ArgumentTypeError, "list of output names"),
    (
        lambda: param_matrix(kernel(), {"K_q": 1.0}, 2),
        zd.ArgumentError,
        "unknown name 'K_q'",
    ),
    (lambda: param_matrix(kernel(), {"K_s": float("nan")}, 2), zd.ArgumentError, "K_s"),
    (lambda: param_matrix(kernel(), [{}], 2), zd.ArgumentError, "one per run"),
    (lambda: param_matrix(kernel(), 3.0, 2), zd.ArgumentTypeError, "list of dicts"),
    (
        lambda: run_batch(kernel(), T, X0, kernel().compiled.param_vector()).responses(
            kernel(), on_failure="ignore"
        ),
        zd.ArgumentError,
        "on_failure",
    ),
    (
        lambda: run_batch(
            kernel(), T, X0, kernel().compiled.param_vector(), outputs=["e"]
        ).responses(kernel()),
        zd.ArgumentError,
        "store_states=True",
    ),
    (
        lambda: simulate_runs(LOOP, T, X0, executor=4),
        zd.ArgumentTypeError,
        "dask.distributed.Client",
    ),
    # monte_carlo
    (mc(keep=-1), zd.ArgumentError, "keep"),
    (mc(keep=1.5), zd.ArgumentTypeError, "keep"),
    (mc(chunksize=0), zd.ArgumentError, "chunksize"),
    (mc(chunksize="big"), zd.ArgumentTypeError, "chunksize"),
    (mc(executor="cluster"), zd.ArgumentTypeError, "executor must be None"),
    (mc(executor=ThreadPoolExecutor(1), threads=2), zd.ArgumentError, "threads"),
    (mc(params={"K_s": float("nan")}), zd.ArgumentError, "K_s"),
    (mc(params={"Ks": 1.0}), zd.ArgumentError, "unknown name 'Ks'"),
    (
        mc(params=[{}, {}], initial_states=[None] * 3),
        zd.ArgumentError,
        "one entry per run",
    ),
    (mc(params=[]), zd.ArgumentError, "no runs"),
    (mc(params=5), zd.ArgumentTypeError, "one entry per run"),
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
    # the dask adapter
    (
        lambda: run_on_client(object(), kernel(), None, T, None, {}, []),
        zd.ArgumentTypeError,
        "dask.distributed.Client",
    ),
    (
        lambda: simulate_on_client(None, kernel(), T, X0, np.zeros(9)),
        zd.ArgumentTypeError,
        "dask.distributed.Client",
    ),
]


@pytest.mark.parametrize(("call", "exc", "fragment"), CASES)
def test_bad_input(call, exc, fragment):
    assert issubclass(exc, zd.ZDControlError)
    with pytest.raises(exc) as info:
        call()
    assert fragment in str(info.value)
