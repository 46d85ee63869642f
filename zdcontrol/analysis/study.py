"""Comparative tracking studies: controllers x scenarios -> table and plots.

:func:`compare` runs every controller on every :class:`Scenario` against a
nonlinear plant (one :func:`~zdcontrol.closed_loop` and one :func:`run_loop`
per pair; :func:`~zdcontrol.digital.simulate_sampled` for a sampled-data
scenario), computes :func:`~zdcontrol.tracking_metrics` and returns a pandas
DataFrame with one row per (controller, scenario). Every run ends with a
:class:`~zdcontrol.RunOutcome`: ``"ok"``, ``"diverged"`` (a state, output or
``u`` left the divergence bound), ``"singular"`` or ``"solver failure"``; a
run that did not end ``"ok"`` stays in the table with its ``status`` and the
time it stopped, and its metrics are NaN (there is no complete response to
measure). An ``"ok"`` run always has finite metrics (``settling_time`` may be
``inf`` when the error never settles to the tolerance).

The scenarios are in :mod:`zdcontrol.analysis.scenarios`, the figures
(:func:`overlay_plot`, one per scenario) in :mod:`zdcontrol.analysis.plots`,
the tables (:func:`step_table`, the ``control.step_info`` figures of the
responses to a smooth step, and :func:`markdown_table`) in
:mod:`zdcontrol.analysis.tables`; this module runs the study and measures
it. The study is generic: the controllers, scenarios and plant are
arguments. The flexible-joint study of
``zdcontrol compare`` is an application of it, in :mod:`zdcontrol.paper`.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal

import control as ct
import numpy as np

from ..base.files import OutputDirectory, output_directory
from ..blocks.loop import closed_loop
from ..blocks.observers import extended_observer
from ..blocks.sampled import sampled
from ..blocks.saturation import saturation
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ModelError,
)
from ..model.base import Model
from ..sim.hybrid import simulate_sampled
from ..sim.options import Method
from ..sim.simulate import simulate
from .checks import check_study
from .metrics import tracking_metrics
from .plots import overlay_plot
from .scenarios import Scenario, _check_scenario, _inputs, _reference_order
from .tables import _pandas, markdown_table, step_table

__all__ = [
    "DIVERGENCE_BOUND",
    "METRICS",
    "Scenario",
    "compare",
    "markdown_table",
    "overlay_plot",
    "run_loop",
    "step_table",
]

#: Default divergence bound of :func:`run_loop` and :func:`compare`: a run
#: whose states, outputs or input exceed it in magnitude is stopped as
#: ``"diverged"``.
DIVERGENCE_BOUND = 1e3


#: The metric columns of :func:`compare`, in order.
METRICS = (
    "iae",
    "ise",
    "itae",
    "max_error",
    "rms_residual",
    "settling_time",
    "peak_u",
    "energy_u",
)


def run_loop(
    loop: ct.InputOutputSystem,
    timepts,
    inputs=0,
    X0=None,
    *,
    divergence_bound: float = DIVERGENCE_BOUND,
    backend: Literal["auto", "python", "numba", "compiled", "control"] = "auto",
    method: Method = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> ct.TimeResponseData:
    """Simulate a loop and record how the run ended, instead of raising.

    The one place where the study and the paper reproduction call
    :func:`~zdcontrol.simulate`, as ``simulate(...,
    divergence_bound=divergence_bound, on_failure="return")``: the run stops
    when a state or an output (``u`` included) of the loop exceeds
    ``divergence_bound`` in magnitude (status ``"diverged"``), at a
    singularity of a control law (``"singular"``) or at a solver failure
    (``"solver failure"``); the response then holds the samples before the
    stop.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The closed loop (e.g. from :func:`~zdcontrol.closed_loop`).
    timepts : array_like
        Increasing sample times.
    inputs : float, array_like or dict, default 0
        Loop inputs, as for :func:`~zdcontrol.simulate`.
    X0 : dict, array_like or None, optional
        Initial state (see :func:`~zdcontrol.initial_state`).
    divergence_bound : float, default 1e3
        The bound on every state and output.
    backend : {"auto", "python", "numba", "compiled", "control"}, default "auto"
        Simulation backend.
    method : str, default "LSODA"
        Integration method.
    rtol, atol : float, default 1e-8, 1e-10
        Solver tolerances.

    Returns
    -------
    control.TimeResponseData
        The response up to where the run stopped, with ``outcome``, a
        :class:`~zdcontrol.RunOutcome`.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For bad arguments (they are not run outcomes).

    Examples
    --------
    A study runs every controller to the end or to its failure, and goes on:

    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> T = np.linspace(0, 2, 201)
    >>> for ctrl, order in [(zd.zd_controller(plant, 10), 4),
    ...                     (zd.pid_controller(plant, kp=300, ki=0, kd=0), 0)]:
    ...     loop = zd.closed_loop(plant, ctrl, zd.reference("sin(t)", order))
    ...     resp = run_loop(loop, T, backend="control")
    ...     print(resp.outcome.status, bool(resp.time[-1] < 2.0))
    ok False
    diverged True
    """
    return simulate(
        loop,
        timepts,
        inputs=inputs,
        X0=X0,
        backend=backend,
        method=method,
        rtol=rtol,
        atol=atol,
        divergence_bound=divergence_bound,
        on_failure="return",
    )


def _run(plant, controller, scenario, samples_per_second, bound, backend, solver):
    if scenario.sampled:
        return _run_sampled(plant, controller, scenario, samples_per_second, bound)
    ref = scenario.reference(_reference_order(controller, plant.noutputs))
    actuator = saturation(scenario.saturation) if scenario.saturation else None
    loop = closed_loop(
        plant,
        controller,
        ref,
        disturbance=any(scenario.disturbances),
        noise=scenario.noise_std > 0,
        actuator=actuator,
        params=scenario.plant_params,
    )
    n = max(round(scenario.t_final * samples_per_second), 2) + 1
    timepts = np.linspace(0.0, scenario.t_final, n)
    return run_loop(
        loop,
        timepts,
        inputs=_inputs(loop, scenario, timepts),
        X0=None if scenario.initial_state is None else dict(scenario.initial_state),
        divergence_bound=bound,
        backend=backend,
        method=solver[0],
        rtol=solver[1],
        atol=solver[2],
    )


def _run_sampled(plant, controller, scenario, samples_per_second, bound):
    """One sampled-data run: a response with an ``outcome``, or a refusal.

    A controller the digital tools refuse (not a symbolic ZD/ZGD/GD-type
    law, or a law with a state other than ``u``) gives the refusal's
    message (a string) instead of a response; the run itself goes through
    :func:`~zdcontrol.simulate_sampled` with the study's divergence bound
    and ``on_failure="return"``, as :func:`run_loop` does for the continuous
    loops.
    """
    n = max(round(scenario.t_final * samples_per_second), 2) + 1
    timepts = np.linspace(0.0, scenario.t_final, n)
    dt = scenario.sample_time
    try:
        block = sampled(controller, dt, method=scenario.hold)
    except (ArgumentError, ArgumentTypeError, ModelError) as exc:
        return str(exc)
    observer = None
    if scenario.observer:
        observer = extended_observer(plant, scenario.measured, dt=dt)
    return simulate_sampled(
        plant,
        block,
        scenario.reference(_reference_order(controller)),
        dt,
        timepts,
        delay=scenario.delay,
        quantization=scenario.encoder_counts,
        noise=scenario.noise_std or None,
        seed=scenario.seed,
        saturation=scenario.saturation,
        observer=observer,
        measured=scenario.measured,
        params=scenario.plant_params,
        divergence_bound=bound,
        on_failure="return",
    )


#: Metrics of a multi-output study that add up over the outputs (or inputs);
#: the others are the worst (largest) over the outputs (or inputs).
_SUMMED = ("iae", "ise", "itae", "energy_u")


_ERROR_METRICS = METRICS[:6]


def _columns(plant) -> list[str]:
    p, m = plant.noutputs, plant.ninputs
    if p == 1 and m == 1:
        return list(METRICS)
    per_output = [f"{k}[{i}]" for k in _ERROR_METRICS for i in range(1, p + 1)]
    per_input = [f"{k}[{j}]" for k in METRICS[6:] for j in range(1, m + 1)]
    return [*METRICS, *per_output, *per_input]


def _metrics(resp, scenario: Scenario, tol: float, plant) -> dict:
    args = (scenario.transient, tol)
    p, m = plant.noutputs, plant.ninputs
    if p == 1 and m == 1:
        metrics = tracking_metrics(resp, *args, t_final=scenario.t_final)
        return {k: getattr(metrics, k) for k in METRICS}
    first = plant.inputs[0]
    errors = [tracking_metrics(resp, *args, f"e{i}", first) for i in range(1, p + 1)]
    inputs = [tracking_metrics(resp, *args, "e1", u) for u in plant.inputs]
    row = {}
    for key, group in zip(METRICS, [errors] * 6 + [inputs] * 2, strict=True):
        values = [getattr(mt, key) for mt in group]
        row[key] = float(sum(values)) if key in _SUMMED else max(values)
        row.update({f"{key}[{i}]": v for i, v in enumerate(values, start=1)})
    return row


def compare(
    controllers: Mapping[str, ct.InputOutputSystem],
    scenarios: Sequence[Scenario],
    plant: Model,
    *,
    samples_per_second: float = 100.0,
    tol: float = 1e-3,
    divergence_bound: float = DIVERGENCE_BOUND,
    backend: Literal["auto", "compiled", "control"] = "auto",
    method: str = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    plot_dir: str | Path | OutputDirectory | None = None,
    plot_prefix: str = "",
    responses: dict | None = None,
    progress: bool = False,
):
    """Run every controller on every scenario and tabulate the metrics.

    Parameters
    ----------
    controllers : mapping of str to control.InputOutputSystem
        Display name to controller block (output ``u``; inputs wired by
        :func:`~zdcontrol.closed_loop`).
    scenarios : sequence of Scenario
        The test conditions.
    plant : Model
        The nonlinear plant (an :class:`~zdcontrol.AffineSystem`, a robot
        from :func:`~zdcontrol.plants.from_urdf`...).
    samples_per_second : float, default 100.0
        Output sampling rate (the solver's steps are adaptive).
    tol : float, default 1e-3
        Threshold of the settling time.
    divergence_bound : float, default 1e3
        A run whose states, outputs or input exceed this magnitude is stopped
        as ``"diverged"`` (see :func:`run_loop`).
    backend : {"auto", "compiled", "control"}, default "auto"
        Simulation backend.
    method : str, default "LSODA"
        Integration method.
    rtol, atol : float, default 1e-8, 1e-10
        Solver tolerances.
    plot_dir : str, Path or OutputDirectory, optional
        When given, write one overlay PNG per scenario there
        (:func:`overlay_plot`), named ``<plot_prefix><scenario>.png``,
        through :class:`~zdcontrol.base.files.OutputDirectory` (created if
        needed; a file zdcontrol did not write is never replaced: pass an
        ``OutputDirectory(..., overwrite=True)`` to replace it).
    plot_prefix : str, default ""
        Prefix of the PNG names (to keep two studies in one directory).
    responses : dict, optional
        When given, filled with the responses keyed by ``(controller,
        scenario)`` of the runs that ended ``"ok"`` or ``"diverged"`` (the
        latter up to where they stopped), for further plots or
        :func:`step_table`.
    progress : bool, default False
        Print one line per run (``[k/N] scenario / controller: status``) to
        standard error.

    Returns
    -------
    pandas.DataFrame
        One row per (controller, scenario), in input order, with columns
        ``controller, scenario, status, t_end``, the :data:`METRICS` and
        ``wall_time`` (seconds). ``status`` is the run's
        :class:`~zdcontrol.RunOutcome` status (``"ok"``, ``"diverged"``,
        ``"singular"`` or ``"solver failure"``) and ``t_end`` the time it
        stopped; the metrics of a run that did not end ``"ok"`` are NaN.

        A sampled-data scenario (:attr:`Scenario.sample_time`) runs
        :func:`~zdcontrol.digital.simulate_sampled` on the controller
        sampled by :func:`~zdcontrol.digital.sampled` with the scenario's
        ``hold`` (the same metric columns; ``u`` is the held command). A
        controller the digital tools do not sample (a linear PID/LQR block,
        a law with a state other than ``u`` such as the integral ZD) is not
        run there: its row has ``status`` ``"refused"`` (not a run outcome),
        ``t_end`` and metrics NaN, and with ``progress`` the reason is
        printed. The divergence bound of a sampled run is checked on its
        recorded outputs (the run is cut at the first sample beyond it).

        For a plant with ``p`` outputs or ``m`` inputs beyond one (a
        :mod:`zdcontrol.model.structure` loop, errors ``e1 .. ep``), the :data:`METRICS`
        columns summarize the outputs (inputs): ``iae``, ``ise``, ``itae``
        and ``energy_u`` are sums, ``max_error``, ``rms_residual``,
        ``settling_time`` and ``peak_u`` the largest value; the columns
        ``max_error[i]`` (and likewise every error metric, ``i = 1 .. p``)
        hold output ``i``'s figure and ``peak_u[j]``, ``energy_u[j]`` input
        ``j``'s (``j = 1 .. m``, in the plant's input order), before
        ``wall_time``.

    Raises
    ------
    ImportError
        If pandas is not installed.
    ArgumentTypeError, ArgumentError
        If ``controllers`` is not a non-empty dict of name to block,
        ``scenarios`` a non-empty list of Scenario, ``plant`` a model,
        ``samples_per_second`` a real number > 0 or ``responses`` a dict.
    ModelError
        If a controller cannot be wired to the plant, or a scenario does not
        fit it: a number of paths other than the plant's outputs, of
        disturbance amplitudes other than its inputs, or a smooth step,
        noise or saturation on a plant with several inputs or outputs, a
        sampled-data scenario on such a plant or with a disturbance.
    ArgumentError
        For a ``plant_params`` or ``measured`` name the plant does not have,
        or a scenario name that cannot be part of a file name (with
        ``plot_dir``).
    OutputExistsError
        If ``plot_dir`` holds, under a plot's name, a file zdcontrol did not
        write (checked before the runs).
    OutputError, UnsafeDirectoryError
        If ``plot_dir`` cannot be created or written, or others can write
        into it.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> table = compare({"ZD": zd.zd_controller(plant, 10)},
    ...                 [Scenario("sine", "sin(t)", t_final=1.0)], plant,
    ...                 samples_per_second=50, backend="control")
    >>> list(table.columns[:4]), table.status.tolist()
    (['controller', 'scenario', 'status', 't_end'], ['ok'])
    """
    pd = _pandas()
    controllers, scenarios, samples_per_second = check_study(
        controllers, scenarios, plant, samples_per_second, responses, Scenario
    )
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ModelError(f"scenario names must be distinct, got {names}")
    for scenario in scenarios:
        _check_scenario(scenario, plant)
    out = None
    if plot_dir is not None:  # checked before the runs: no file in the way
        out = output_directory(plot_dir)
        out.check(f"{plot_prefix}{s.name}.png" for s in scenarios)
    columns = _columns(plant)
    rows, store = [], {}
    total = len(scenarios) * len(controllers)
    for scenario in scenarios:
        for cname, controller in controllers.items():
            start = time.perf_counter()
            resp = _run(
                plant,
                controller,
                scenario,
                samples_per_second,
                divergence_bound,
                backend,
                (method, rtol, atol),
            )
            refused = isinstance(resp, str)
            status, t_end = (
                ("refused", math.nan)
                if refused
                else (resp.outcome.status, resp.outcome.t_stop)
            )
            row: dict[str, object] = {
                "controller": cname,
                "scenario": scenario.name,
                "status": status,
                "t_end": t_end,
            }
            row.update(dict.fromkeys(columns, math.nan))
            if not refused and resp.outcome.ok:
                row.update(_metrics(resp, scenario, tol, plant))
            if status in ("ok", "diverged") and resp.time.size:
                store[cname, scenario.name] = resp
            row["wall_time"] = time.perf_counter() - start
            rows.append(row)
            if progress:
                detail = resp if refused else f"{row['wall_time']:.2f} s"
                print(
                    f"[{len(rows)}/{total}] {scenario.name} / {cname}: "
                    f"{status} ({detail})",
                    file=sys.stderr,
                    flush=True,
                )
    table = pd.DataFrame(rows)
    if responses is not None:
        responses.update(store)
    if out is not None:
        for scenario in scenarios:
            rows_here = table[table.scenario == scenario.name]
            notes = {
                r.controller: f"{r.status} at t = {r.t_end:.3g}"
                for r in rows_here.itertuples()
                if r.status != "ok"
            }
            fig = overlay_plot(
                {c: store.get((c, scenario.name)) for c in controllers},
                scenario,
                notes,
                controls=list(plant.inputs) if plant.noutputs > 1 else None,
            )
            out.save_figure(f"{plot_prefix}{scenario.name}.png", fig, dpi=110)
    return table
