"""The engine: many runs of one loop as arrays, :func:`run_batch`.

:func:`run_plan` is what :func:`~zdcontrol.simulate_many` and
:func:`run_batch` share: the backend chosen for the plan, its chunks
executed where the plan says, the runs joined in order. :func:`run_batch`
returns the runs as arrays (:class:`~zdcontrol.sim.response.Runs`), with
only the outputs asked for, for sweeps that do not need python-control
responses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import control as ct
import numpy as np

from ..base.validation import check_int
from ..exceptions import ArgumentError, ArgumentTypeError
from .backends.choice import choose
from .execute import Progress, chunks, execute
from .options import MAX_STEPS
from .plan import RunPlan, plan_call
from .response import Runs

__all__ = ["check_threads", "output_rows", "run_batch", "run_plan"]


def check_threads(threads, plan: RunPlan) -> int | None:
    """The threads for a plan's in-process runs, checked.

    Parameters
    ----------
    threads : int or None
        Threads asked for (>= 1), or None.
    plan : RunPlan
        The plan (its executor must be None when threads are given).

    Returns
    -------
    int or None

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a number below 1, not an int, or threads with an executor.
    """
    if threads is None:
        return None
    threads = check_int(threads, "threads", low=1)
    if plan.executor is not None:
        raise ArgumentError(
            "threads applies to the runs in this process (executor=None); an "
            "executor's tasks run with one thread each"
        )
    return threads


def output_rows(labels, outputs) -> np.ndarray | None:
    """The rows of the named outputs (None: all).

    Parameters
    ----------
    labels : sequence of str
        The loop's outputs.
    outputs : sequence of str or None

    Returns
    -------
    numpy.ndarray of int or None

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For an unknown name, or not a list of names.
    """
    if outputs is None:
        return None
    if isinstance(outputs, str) or not isinstance(outputs, Sequence):
        raise ArgumentTypeError(
            f"outputs must be a list of output names, got {type(outputs).__name__}"
        )
    rows = []
    for name in outputs:
        if name not in labels:
            raise ArgumentError(
                f"unknown output {name!r}; the loop's outputs are {list(labels)}"
            )
        rows.append(list(labels).index(name))
    return np.array(rows, dtype=np.int64)


def run_plan(
    plan: RunPlan,
    loop: ct.InputOutputSystem,
    *,
    outputs: np.ndarray | None = None,
    store_states: bool = True,
    threads: int | None = None,
    progress: bool = False,
    desc: str = "runs",
) -> tuple[Runs, RunPlan, float]:
    """Run a plan: the backend chosen, its chunks executed, the runs joined.

    Parameters
    ----------
    plan, loop
        As :func:`~zdcontrol.sim.backends.choice.choose`.
    outputs : numpy.ndarray of int, optional
        The output rows to keep (None: all).
    store_states : bool, default True
        Keep the sampled states.
    threads : int, optional
        Threads for the in-process runs (>= 1).
    progress : bool, default False
        Show a progress bar.
    desc : str, default "runs"
        Its label.

    Returns
    -------
    runs : Runs
    plan, spent
        As :func:`~zdcontrol.sim.backends.choice.choose`.
    """
    threads = check_threads(threads, plan)
    backend, plan, spent = choose(plan, loop, stacklevel=3)
    bar = Progress(plan.nruns, progress, desc)
    try:
        parts = execute(
            backend, chunks(plan, outputs=outputs, store_states=store_states),
            plan.executor, threads=threads, progress=bar,
        )  # fmt: skip
    finally:
        bar.close()
    return Runs.concat(parts), plan, spent


def run_batch(
    loop: ct.InputOutputSystem,
    timepts,
    initial_states=None,
    params=None,
    *,
    inputs=0,
    X0s=None,
    backend="auto",
    method="auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    solver_kwargs: Mapping[str, float] | None = None,
    divergence_bound: float | None = None,
    max_steps: int = MAX_STEPS,
    executor=None,
    chunksize: int | None = None,
    threads: int | None = None,
    store_states: bool = True,
    outputs: Sequence[str] | None = None,
) -> Runs:
    """Integrate many runs of one loop and return them as arrays.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop.
    timepts : array_like
        Increasing sample times, shared by the runs.
    initial_states, params, inputs, X0s, backend, method, rtol, atol,
    solver_kwargs, divergence_bound, max_steps, executor, chunksize
        As :func:`~zdcontrol.simulate_many` (``method`` defaults to
        ``"auto"``: the Adams kernel, LSODA for the runs it finds stiff).
    threads : int, optional
        Threads for the in-process runs (the numba kernels release the GIL).
    store_states : bool, default True
        Keep the sampled states (else ``states`` has no samples).
    outputs : list of str, optional
        The outputs to keep (default: all).

    Returns
    -------
    Runs
        ``states`` ``(nruns, nstates, N)``, ``outputs`` ``(nruns, k, N)``
        (NaN after a run's stop), ``status``, ``t_stop``, ``errors``,
        ``methods``, ``steps``.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For bad arguments: those of every entry point (checked by the run
        plan), unknown ``outputs``, a ``store_states`` that is not a bool.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> res = run_batch(loop, np.linspace(0, 5, 51), [[0.1, 0, 0, 0],
    ...                 [-0.1, 0, 0, 0]], outputs=["e"], backend="python")
    >>> res.status, res.outputs.shape
    (['ok', 'ok'], (2, 1, 51))
    >>> bool(np.all(np.abs(res.outputs[:, 0, -1]) < 1e-6))
    True
    """
    plan = plan_call(loop, timepts, locals())
    rows = output_rows(plan.signature.output_labels, outputs)
    if not isinstance(store_states, bool):
        raise ArgumentTypeError(
            f"store_states must be True or False, got {store_states!r}"
        )
    runs, _, _ = run_plan(
        plan, loop, outputs=rows, store_states=store_states, threads=threads
    )
    return runs
