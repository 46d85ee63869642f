"""Many simulations of one loop: :func:`simulate_many`.

The runs (one per initial state and/or parameter set) are planned once
(every argument checked before anything runs, :mod:`zdcontrol.sim.plan`),
split into chunks and executed serially or by any executor
(:mod:`zdcontrol.sim.execute`): a process pool, threads, or a
``dask.distributed`` client. On the fused backends the loop is compiled once
and the workers receive the picklable
:class:`~zdcontrol.CompiledLoop` (its generated source); on
``backend="control"`` they receive the loop itself (blocks pickle). Each run
is integrated by itself, so the executor never changes the numbers; results
come back in the order of the runs, each with its
:class:`~zdcontrol.RunOutcome`; a failed run is never lost.
"""

from __future__ import annotations

from collections.abc import Mapping
from concurrent.futures import Executor
from typing import Literal

import control as ct
import numpy as np

from ..exceptions import ArgumentError, ArgumentTypeError
from .engine import run_plan
from .options import MAX_STEPS, Method
from .plan import plan_call
from .response import deliver, responses
from .simulate import Backend

__all__ = ["combined", "simulate_many"]


def combined(items: list) -> ct.TimeResponseData:
    """Runs of one loop as one multi-trace response.

    Parameters
    ----------
    items : list of control.TimeResponseData
        The runs (every one ``"ok"``).

    Returns
    -------
    control.TimeResponseData
        Outputs of shape ``(noutputs, nruns, ntimes)``.

    Raises
    ------
    ArgumentError
        If a run failed.
    """
    failed = [i for i, r in enumerate(items) if not r.outcome.ok]
    if failed:
        raise ArgumentError(
            f"cannot combine the runs: runs {failed} failed (use combine=False "
            "with on_failure='return' to inspect them)"
        )
    first = items[0]
    return ct.TimeResponseData(
        first.time,
        np.stack([r.outputs for r in items], axis=1),
        np.stack([r.states for r in items], axis=1),
        np.stack([r.inputs for r in items], axis=1),
        issiso=False,
        output_labels=first.output_labels,
        state_labels=first.state_labels,
        input_labels=first.input_labels,
        title=first.title,
        sysname=first.sysname,
        multi_trace=True,
        plot_inputs=first.plot_inputs,
        trace_labels=[f"run {i}" for i in range(len(items))],
    )


def simulate_many(
    loop: ct.InputOutputSystem,
    timepts,
    initial_states=None,
    params=None,
    *,
    inputs=0,
    X0s=None,
    executor: Executor | int | None = None,
    chunksize: int | None = None,
    backend: Backend = "auto",
    method: Method = "auto",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    solver_kwargs: Mapping[str, float] | None = None,
    divergence_bound: float | None = None,
    max_steps: int = MAX_STEPS,
    on_failure: Literal["raise", "return"] = "raise",
    combine: bool = False,
    progress: bool = True,
) -> list | ct.TimeResponseData:
    """Simulate one loop from many initial states and/or parameter sets.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (see :func:`~zdcontrol.simulate`).
    timepts : array_like
        Strictly increasing sample times, shared by all runs.
    initial_states : list, array or DataFrame, optional
        One initial state per run: a list (each a dict or a vector, as
        ``initial_state`` of :func:`~zdcontrol.simulate`), an ``(nruns,
        nstates)`` array or a DataFrame whose columns are state names; None:
        the default state for every run.
    params : dict, list of dicts or DataFrame, optional
        One parameter set for all runs (a dict), or one per run (a list, or
        a DataFrame whose columns are parameter names). When both
        ``initial_states`` and ``params`` are given per run they must have
        the same length (run ``i`` uses ``initial_states[i]`` and
        ``params[i]``).
    inputs : float, array_like or dict, default 0
        Loop inputs, shared by all runs (as :func:`~zdcontrol.simulate`).
    X0s : sequence, optional
        Alias of ``initial_states`` (give one of them).
    executor : None, int, concurrent.futures.Executor or dask Client
        Where the runs happen, never how they are integrated (every run is
        integrated by itself, so every executor gives the serial arrays to
        the last bit): None runs serially in this process; an int ``n``
        creates (and shuts down) a process pool of ``n`` workers (at most
        one per chunk, and at most 4 per core of the machine); any Executor
        (threads, processes) is used as it is; a ``dask.distributed.Client``
        runs the chunks on its cluster, the backend sent to each worker once.
        Ctrl-C cancels the pending chunks.
    chunksize : int, optional
        Runs per task (``>= 1``; default ``nruns // 50``, at least 1, i.e.
        about 50 tasks).
    backend : {"auto", "python", "numba", "control", "compiled"}, default "auto"
        As :func:`~zdcontrol.simulate`; ``"auto"`` counts this call's runs.
    method : str, default "auto"
        As :func:`~zdcontrol.simulate`. The default is the batch engine:
        ``"auto"`` integrates the runs of a chunk in one call of the Adams
        kernel (several times fewer right-hand-side evaluations than an
        explicit Runge–Kutta pair on this library's smooth loops, no
        per-step Python), and the runs it finds stiff with LSODA; on
        python-control (``backend="control"`` or a loop that cannot be
        fused) ``"auto"`` is LSODA. ``method="LSODA"`` gives the arrays of
        :func:`~zdcontrol.simulate` (whose default it is) to the last bit.
    rtol, atol, solver_kwargs, divergence_bound, max_steps
        As :func:`~zdcontrol.simulate`.
    on_failure : {"raise", "return"}, default "raise"
        On a failed run, raise the error of the first failed run (in run
        order), or keep going and return every run, failed ones truncated
        with their ``outcome``.
    combine : bool, default False
        Return one multi-trace :class:`control.TimeResponseData` (outputs of
        shape ``(noutputs, nruns, ntimes)``) instead of a list.
    progress : bool, default True
        Show a progress bar (tqdm when installed, else a counter on stderr).

    Returns
    -------
    list of control.TimeResponseData, or control.TimeResponseData
        In the order of the runs; each response has ``outcome`` and ``info``
        (as :func:`~zdcontrol.simulate`; ``info.compile_time`` is the
        loop's compilation cost on the first response, else 0.0).

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For bad arguments (those of :func:`~zdcontrol.simulate`, checked by
        the same run plan): inconsistent or empty run lists, a dict where a
        list of runs is expected, bad states, inputs, parameter names,
        ``chunksize`` or ``executor`` (too many processes, a closed dask
        Client); ``combine=True`` with failed runs.
    SingularityError, DivergenceError, SimulationError
        With ``on_failure="raise"``, from the first failed run.

    Warns
    -----
    FallbackWarning
        When the loop cannot be compiled: the runs then go through the
        python-control backend.

    See Also
    --------
    simulate : One run.
    monte_carlo : Per-run metrics instead of trajectories, in bounded memory.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> runs = zd.simulate_many(loop, np.linspace(0, 1, 11),
    ...                         [{"x1": 0.1}, {"x1": -0.1}],
    ...                         progress=False, backend="python")
    >>> [float(r.states[0, 0]) for r in runs], runs[0].outcome.status
    ([0.1, -0.1], 'ok')
    """
    plan = plan_call(loop, timepts, locals())
    if not isinstance(combine, bool):
        raise ArgumentTypeError(f"combine must be True or False, got {combine!r}")
    runs, plan, spent = run_plan(
        plan, loop, progress=bool(progress), desc="simulate_many"
    )
    out = deliver(responses(plan.signature, runs, plan.params, spent), plan.on_failure)
    return combined(out) if combine else out
