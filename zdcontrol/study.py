"""Comparative tracking studies: controllers x scenarios -> table and plots.

:func:`compare` runs every controller on every :class:`Scenario` against the
nonlinear plant (one :func:`~zdcontrol.closed_loop` and one
:func:`~zdcontrol.simulate` per pair), computes
:func:`~zdcontrol.tracking_metrics` and returns a pandas DataFrame with one
row per (controller, scenario). A run that hits a singularity or whose
integration fails stays in the table with its ``status`` and the time it
reached; its metrics are NaN (there is no complete response to measure). A
finished run always has finite metrics (``settling_time`` may be ``inf``
when the error never settles to the tolerance).

:func:`step_table` gives the ``control.step_info`` figures of the responses
to a smooth step, :func:`overlay_plot` one figure per scenario, and
``zdcontrol compare --out DIR`` writes all of it.

The study's choices live here, in :func:`default_controllers` and
:func:`default_scenarios`.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import control as ct
import numpy as np
import sympy as sp

from .affine import AffineSystem
from .blocks import SymbolicIOSystem
from .controllers import gd_controller, zd_controller, zgd_controller
from .exceptions import (
    ModelError,
    ReferenceSignalError,
    SimulationError,
    SingularityError,
)
from .linear import lqr_tracker, pid_controller
from .loop import closed_loop
from .metrics import _signal, tracking_metrics
from .plants import flexible_joint
from .reference import reference, smooth_step
from .simulate import BACKENDS, simulate

__all__ = [
    "ETA",
    "LAMBDA",
    "METRICS",
    "Scenario",
    "add_arguments",
    "compare",
    "default_controllers",
    "default_scenarios",
    "overlay_plot",
    "saturation",
    "step_table",
]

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


def _pandas():
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "comparison tables need pandas; install it with "
            "`pip install 'zdcontrol[tables]'`"
        ) from exc
    return pd


@dataclass(frozen=True)
class Scenario:
    """One test condition of a comparative study.

    Parameters
    ----------
    name : str
        Short identifier (used as the table's ``scenario`` and the PNG name).
    path : str or sympy.Expr, optional
        Desired path ``y_d(t)``; ignored when ``step`` is given.
    t_final : float, default 20.0
        Horizon in seconds.
    step : float, optional
        Amplitude of a :func:`~zdcontrol.smooth_step` reference instead of
        ``path``.
    step_rate : float, default 2.0
        Prefilter pole of the smooth step (1/s).
    step_order : int, default 4
        Smoothness of the smooth step (its derivatives up to this order
        start at zero). Every controller follows the same path, whatever
        number of derivatives it reads, so this must be at least the highest
        derivative any controller reads (4 for the flexible joint's ``y1``).
    plant_params : mapping, optional
        Plant parameter overrides (the controllers keep their design model),
        for model-mismatch studies.
    noise_std : float, default 0.0
        Standard deviation of white Gaussian noise added to every signal the
        controller measures, sampled on the time grid (seeded).
    disturbance : float, default 0.0
        Amplitude of a step input disturbance added to ``u`` at the plant.
    disturbance_time : float, default 0.0
        When the disturbance step starts.
    saturation : float, optional
        Actuator limit ``|u| <= saturation`` (a :func:`saturation` block).
    t_transient : float, optional
        Start of the steady-state window of the metrics (default: half the
        horizon).
    seed : int, default 0
        Seed of the noise generator.
    description : str, default ""
        One line for the report.

    Raises
    ------
    ModelError
        For a name that is not an identifier, both or neither of ``path`` and
        ``step``, a ``t_final`` that is not > 0, a negative ``noise_std`` or
        a ``saturation`` that is not > 0.

    Examples
    --------
    >>> sc = Scenario("ramp", path="0.1*t", t_final=4.0)
    >>> sc.transient
    2.0
    >>> sc.reference(4).output_labels
    ['yd[0]', 'yd[1]', 'yd[2]', 'yd[3]', 'yd[4]']
    >>> Scenario("bad", path="sin(t)", step=1.0)
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ModelError: scenario bad: give exactly one of path, step
    """

    name: str
    path: str | sp.Expr | None = None
    t_final: float = 20.0
    step: float | None = None
    step_rate: float = 2.0
    step_order: int = 4
    plant_params: Mapping[str, float] | None = field(default=None)
    noise_std: float = 0.0
    disturbance: float = 0.0
    disturbance_time: float = 0.0
    saturation: float | None = None
    t_transient: float | None = None
    seed: int = 0
    description: str = ""

    def __post_init__(self):
        if not self.name or not self.name.replace("_", "").replace("-", "").isalnum():
            raise ModelError(
                f"a scenario name must be a non-empty identifier, got {self.name!r}"
            )
        if (self.path is None) == (self.step is None):
            raise ModelError(f"scenario {self.name}: give exactly one of path, step")
        if not (math.isfinite(self.t_final) and self.t_final > 0):
            raise ModelError(f"scenario {self.name}: t_final must be > 0")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ModelError(f"scenario {self.name}: noise_std must be >= 0")
        if self.saturation is not None and not self.saturation > 0:
            raise ModelError(f"scenario {self.name}: saturation must be > 0")

    @property
    def transient(self) -> float:
        """Start of the steady-state window (``t_transient`` or ``t_final/2``)."""
        return self.t_final / 2 if self.t_transient is None else self.t_transient

    def reference(self, order: int) -> SymbolicIOSystem:
        """The reference block of this scenario, with derivatives up to ``order``.

        Parameters
        ----------
        order : int
            Highest derivative the controller reads.

        Returns
        -------
        SymbolicIOSystem

        Raises
        ------
        ReferenceSignalError
            If a smooth-step scenario is asked for more derivatives than its
            ``step_order``.
        """
        if self.step is None:
            return reference(self.path, order)
        if order > self.step_order:
            raise ReferenceSignalError(
                f"scenario {self.name}: the smooth step is {self.step_order} times "
                f"smoothly differentiable at t = 0, the controller reads {order} "
                "derivatives; raise step_order"
            )
        path = smooth_step(self.step, self.step_order, self.step_rate).path
        return reference(path, order)


def saturation(limit: float, name: str = "sat") -> SymbolicIOSystem:
    """A static actuator saturation ``w = min(max(v, -limit), limit)``.

    Parameters
    ----------
    limit : float
        The bound, > 0.
    name : str, default "sat"
        Block name.

    Returns
    -------
    SymbolicIOSystem
        Input ``v``, output ``w``; usable as ``closed_loop(..., actuator=)``.

    Raises
    ------
    ModelError
        If ``limit`` is not finite and > 0.

    Examples
    --------
    >>> sat = saturation(2.0)
    >>> [float(sat.output(0, [], [v])[0]) for v in (-5.0, 1.0, 5.0)]
    [-2.0, 1.0, 2.0]
    """
    if not (math.isfinite(limit) and limit > 0):
        raise ModelError(f"the saturation limit must be finite and > 0, got {limit}")
    v = sp.Symbol("v", real=True)
    return SymbolicIOSystem(
        states=[],
        inputs=[v],
        dynamics=[],
        outputs=[sp.Max(-limit, sp.Min(limit, v))],
        input_names=["v"],
        output_names=["w"],
        name=name,
    )


#: ZD design parameter of the default study (every ``lambda_i``).
LAMBDA = 10.0
#: ZGD/GD gain of the default study.
ETA = 1e-5


def default_controllers(
    plant: AffineSystem | None = None, lam: float = LAMBDA, eta: float = ETA
) -> dict[str, ct.InputOutputSystem]:
    """The five controllers of the default study, designed on ``plant``.

    ZD, ZGD and GD with all ``lambda_i = lam`` (for the flexible joint's
    ``y1`` the ZD error poles are then at ``-lam``), ZGD/GD with gain
    ``eta`` (``eta a^2`` is the rate at which ``u`` follows the ZD law; with
    ``a = 26833`` and ``eta = 1e-5`` that is about 7200/s), and the PID and
    LQR baselines with their documented defaults (:func:`pid_controller`,
    :func:`lqr_tracker`) on the linearization at the origin.

    Parameters
    ----------
    plant : AffineSystem, optional
        Design model (default: the flexible joint with ``y1 = x1 + x3``).
    lam : float, default 10.0
        ZD design parameter.
    eta : float, default 1e-5
        ZGD/GD gain.

    Returns
    -------
    dict of str to control.InputOutputSystem
        Keys ``ZD, ZGD, GD, PID, LQR``.

    Examples
    --------
    >>> controllers = default_controllers()
    >>> list(controllers)
    ['ZD', 'ZGD', 'GD', 'PID', 'LQR']
    >>> [c.output_labels for c in controllers.values()]
    [['u'], ['u'], ['u'], ['u'], ['u']]
    >>> controllers["PID"].input_labels, controllers["ZGD"].x0
    (['e'], {'u': 0.0})
    """
    plant = flexible_joint() if plant is None else plant
    return {
        "ZD": zd_controller(plant, lam),
        "ZGD": zgd_controller(plant, lam, eta=eta),
        "GD": gd_controller(plant, lam, eta=eta),
        "PID": pid_controller(plant),
        "LQR": lqr_tracker(plant),
    }


def default_scenarios(quick: bool = False) -> list[Scenario]:
    """The scenarios of the default study of the flexible joint (``y1``).

    ``path1`` and ``path2`` are the paper's two linear-output paths; ``step``
    a smooth step of 0.5 rad (prefilter pole at 4 rad/s, 10-90 % rise of about
    1.3 s); ``mismatch`` is ``path1`` on a plant with
    ``J_l`` 20 % larger and ``K_s`` 20 % smaller than the design model;
    ``noise`` adds white noise of standard deviation 1e-3 (rad, rad/s) to the
    measurements; ``disturbance`` a 0.5 V step at the plant input from mid
    horizon; ``saturation`` limits the input to 1.5 V (the gravity load alone
    needs up to about 1.15 V at ``y = pi/2``).

    Parameters
    ----------
    quick : bool, default False
        Horizons of 6 s instead of 20 s (for smoke runs and tests).

    Returns
    -------
    list of Scenario

    Examples
    --------
    >>> [sc.name for sc in default_scenarios()]
    ['path1', 'path2', 'step', 'mismatch', 'noise', 'disturbance', 'saturation']
    >>> {sc.t_final for sc in default_scenarios(quick=True)}
    {6.0}
    """
    T = 6.0 if quick else 20.0
    p1 = "pi*sin(t)/4 + pi/4"
    mismatch = {"J_l": 0.0059 * 1.2, "K_s": 1.61 * 0.8}
    return [
        Scenario("path1", p1, T, description="paper path y1d = pi sin(t)/4 + pi/4"),
        Scenario(
            "path2",
            "sin(t)*exp(-t/20)",
            T,
            description="paper path y1d = sin(t) exp(-t/20)",
        ),
        Scenario(
            "step",
            step=0.5,
            step_rate=4.0,
            t_final=T,
            description="smooth step of 0.5 rad, prefilter (4/(s+4))^5",
        ),
        Scenario(
            "mismatch",
            p1,
            T,
            plant_params=mismatch,
            description="path1, plant J_l +20 %, K_s -20 %",
        ),
        Scenario(
            "noise", p1, T, noise_std=1e-3, description="path1, measurement noise 1e-3"
        ),
        Scenario(
            "disturbance",
            p1,
            T,
            disturbance=0.5,
            disturbance_time=T / 2,
            description="path1, 0.5 V input step at mid horizon",
        ),
        Scenario(
            "saturation", p1, T, saturation=1.5, description="path1, |u| <= 1.5 V"
        ),
    ]


def _reference_order(controller) -> int:
    orders = [
        int(lab[3:-1])
        for lab in controller.input_labels
        if lab.startswith("yd[") and lab.endswith("]")
    ]
    return max(orders, default=0)


def _inputs(loop, scenario: Scenario, timepts: np.ndarray) -> dict:
    inputs = {}
    if scenario.disturbance:
        inputs["d"] = np.where(
            timepts >= scenario.disturbance_time, scenario.disturbance, 0.0
        )
    noise = [lab for lab in loop.input_labels if lab.startswith("n[")]
    if noise:
        rng = np.random.default_rng(scenario.seed)
        values = rng.normal(0.0, scenario.noise_std, (len(noise), timepts.size))
        inputs.update(zip(noise, values, strict=True))
    return inputs


def _default_backend() -> str:
    return "auto" if "auto" in BACKENDS else "control"


def _run(plant, controller, scenario, samples_per_second, backend, sim_kw):
    ref = scenario.reference(_reference_order(controller))
    actuator = saturation(scenario.saturation) if scenario.saturation else None
    loop = closed_loop(
        plant,
        controller,
        ref,
        disturbance=bool(scenario.disturbance),
        noise=scenario.noise_std > 0,
        actuator=actuator,
        params=scenario.plant_params,
    )
    n = max(round(scenario.t_final * samples_per_second), 2) + 1
    timepts = np.linspace(0.0, scenario.t_final, n)
    return simulate(
        loop,
        timepts,
        inputs=_inputs(loop, scenario, timepts),
        backend=backend,
        **sim_kw,
    )


def compare(
    controllers: Mapping[str, ct.InputOutputSystem] | None = None,
    scenarios: Sequence[Scenario] | None = None,
    plant: AffineSystem | None = None,
    *,
    samples_per_second: float = 100.0,
    tol: float = 1e-3,
    divergence: float = 100.0,
    backend: str | None = None,
    plot_dir: str | Path | None = None,
    responses: dict | None = None,
    progress: bool = False,
    **sim_kw,
):
    """Run every controller on every scenario and tabulate the metrics.

    Parameters
    ----------
    controllers : mapping of str to control.InputOutputSystem, optional
        Display name to controller block (output ``u``; inputs wired by
        :func:`~zdcontrol.closed_loop`). Default: :func:`default_controllers`.
    scenarios : sequence of Scenario, optional
        Default: :func:`default_scenarios`.
    plant : AffineSystem, optional
        The nonlinear plant (default: the flexible joint, ``y1``).
    samples_per_second : float, default 100.0
        Output sampling rate (the solver's steps are adaptive).
    tol : float, default 1e-3
        Threshold of the settling time.
    divergence : float, default 100.0
        A finished run with ``max |e| > divergence`` is marked
        ``"diverged"`` (its metrics are kept).
    backend : str, optional
        Simulation backend (default ``"auto"`` when available, else
        ``"control"``).
    plot_dir : str or Path, optional
        When given, write one overlay PNG per scenario there
        (:func:`overlay_plot`).
    responses : dict, optional
        When given, filled with the responses keyed by ``(controller,
        scenario)`` (failed runs are absent), for further plots or
        :func:`step_table`.
    progress : bool, default False
        Print one line per run (``[k/N] scenario / controller: status``) to
        standard error.
    **sim_kw
        More keywords for :func:`~zdcontrol.simulate` (``method``, ``rtol``,
        ``atol``...).

    Returns
    -------
    pandas.DataFrame
        One row per (controller, scenario), in input order, with columns
        ``controller, scenario, status, t_end``, the :data:`METRICS` and
        ``wall_time`` (seconds). ``status`` is ``"ok"``, ``"diverged"``,
        ``"singular"`` (a :class:`~zdcontrol.SingularityError`) or
        ``"failed"`` (a :class:`~zdcontrol.SimulationError`); ``t_end`` is
        the last time reached.

    Raises
    ------
    ImportError
        If pandas is not installed.
    ModelError
        If a controller cannot be wired to the plant.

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
    plant = flexible_joint() if plant is None else plant
    controllers = default_controllers(plant) if controllers is None else controllers
    scenarios = default_scenarios() if scenarios is None else list(scenarios)
    backend = _default_backend() if backend is None else backend
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ModelError(f"scenario names must be distinct, got {names}")
    rows, store = [], {}
    total = len(scenarios) * len(controllers)
    for scenario in scenarios:
        for cname, controller in controllers.items():
            row = {
                "controller": cname,
                "scenario": scenario.name,
                "status": "ok",
                "t_end": scenario.t_final,
            }
            row.update(dict.fromkeys(METRICS, math.nan))
            start = time.perf_counter()
            try:
                resp = _run(
                    plant,
                    controller,
                    scenario,
                    samples_per_second,
                    backend,
                    sim_kw,
                )
            except SingularityError as exc:
                row.update(status="singular", t_end=exc.t)
            except SimulationError as exc:
                row.update(status="failed", t_end=math.nan if exc.t is None else exc.t)
            else:
                metrics = tracking_metrics(
                    resp, scenario.transient, tol, t_final=scenario.t_final
                )
                row.update({k: getattr(metrics, k) for k in METRICS})
                row["t_end"] = float(resp.time[-1])
                if np.max(np.abs(_signal(resp, "e"))) > divergence:
                    row["status"] = "diverged"
                store[cname, scenario.name] = resp
            row["wall_time"] = time.perf_counter() - start
            rows.append(row)
            if progress:
                print(
                    f"[{len(rows)}/{total}] {scenario.name} / {cname}: "
                    f"{row['status']} ({row['wall_time']:.2f} s)",
                    file=sys.stderr,
                    flush=True,
                )
    table = pd.DataFrame(rows)
    if responses is not None:
        responses.update(store)
    if plot_dir is not None:
        out = Path(plot_dir)
        out.mkdir(parents=True, exist_ok=True)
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
            )
            fig.savefig(out / f"{scenario.name}.png", dpi=110)
    return table


def overlay_plot(
    responses: Mapping[str, ct.TimeResponseData | None],
    scenario,
    notes: Mapping[str, str] | None = None,
):
    """One figure per scenario: output, tracking error and input of every run.

    Parameters
    ----------
    responses : mapping of str to control.TimeResponseData or None
        Controller name to its response; None (a run that did not finish, or
        one left out) is not drawn.
    scenario : Scenario or str
        The scenario (or its name), for the title.
    notes : mapping of str to str, optional
        Controller name to a note listed under the title (for example
        ``"singular at t = 0"``); a controller with a note is not drawn.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing the time axis: ``y`` with the desired
        path, ``|e|`` on a log scale (floored at 1e-12), and the controller's
        command ``u`` (before any actuator block).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 1, 11)
    >>> resp = ct.TimeResponseData(t, np.vstack([t, t, 0 * t + 1e-3, -t]),
    ...                            output_labels=["y", "yd", "e", "u"], issiso=False)
    >>> fig = overlay_plot({"demo": resp}, "ramp")
    >>> [ax.get_ylabel()[:6] for ax in fig.axes]
    ['output', 'tracki', 'contro']
    """
    from matplotlib.figure import Figure

    notes = dict(notes or {})
    name = getattr(scenario, "name", str(scenario))
    text = getattr(scenario, "description", "")
    fig = Figure(figsize=(8, 8), layout="constrained")
    ax_y, ax_e, ax_u = fig.subplots(3, 1, sharex=True)
    ref_drawn = False
    for cname, resp in responses.items():
        if resp is None or cname in notes:
            continue
        t = resp.time
        out = {k: _signal(resp, k) for k in ("y", "yd", "e", "u")}
        if not ref_drawn:
            ax_y.plot(t, out["yd"], "k--", lw=1.5, label="desired $y_d$")
            ref_drawn = True
        (line,) = ax_y.plot(t, out["y"], lw=1.2, label=cname)
        color = line.get_color()
        ax_e.semilogy(t, np.maximum(np.abs(out["e"]), 1e-12), lw=1.2, color=color)
        ax_u.plot(t, out["u"], lw=1.2, color=color)
    ax_y.set_ylabel("output y (rad)")
    ax_e.set_ylabel("tracking error |e| = |y - yd| (rad)")
    ax_u.set_ylabel("controller command u (V)")
    ax_u.set_xlabel("time t (s)")
    for ax in (ax_y, ax_e, ax_u):
        ax.grid(True, alpha=0.3)
    if ref_drawn:
        ax_y.legend(loc="best", fontsize="small")
    title = f"scenario {name}" + (f": {text}" if text else "")
    if notes:
        title += "\nnot drawn: " + "; ".join(f"{c} ({n})" for c, n in notes.items())
    fig.suptitle(title)
    return fig


def step_table(
    responses: Mapping[str, ct.TimeResponseData],
    final_value: float,
    settling_threshold: float = 0.02,
    rise_limits: tuple[float, float] = (0.1, 0.9),
):
    """``control.step_info`` figures of the responses to a step reference.

    The figures are computed by :func:`control.step_info` on the sampled
    output ``y`` (and, in the first row ``"reference"``, on the desired path
    itself: a smooth step has its own rise time, which bounds what any
    controller can reach).

    Parameters
    ----------
    responses : mapping of str to control.TimeResponseData
        Controller name to its response to the step scenario.
    final_value : float
        The step's final value (the amplitude of the smooth step).
    settling_threshold : float, default 0.02
        Settling band, relative to ``final_value``.
    rise_limits : tuple, default (0.1, 0.9)
        Rise-time limits, relative to ``final_value``.

    Returns
    -------
    pandas.DataFrame
        Columns ``controller, rise_time, settling_time, overshoot`` (in %),
        ``undershoot`` (in %), ``peak``, ``peak_time``,
        ``steady_state_error`` (``|y(T) - final_value|``).

    Raises
    ------
    ValueError
        If ``final_value`` is zero or not finite.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 20, 20001)
    >>> y = 1 - np.exp(-t)
    >>> resp = ct.TimeResponseData(t, np.vstack([y, y]), output_labels=["y", "yd"],
    ...                            issiso=False)
    >>> row = step_table({"first order": resp}, 1.0).iloc[1]  # ln 9, ln 50
    >>> float(round(row.rise_time, 2)), float(round(row.settling_time, 2))
    (2.2, 3.91)
    """
    pd = _pandas()
    if not (math.isfinite(final_value) and final_value != 0):
        raise ValueError(f"final_value must be finite and non-zero, got {final_value}")
    curves = [(name, resp.time, _signal(resp, "y")) for name, resp in responses.items()]
    if curves:
        first = next(iter(responses.values()))
        curves.insert(0, ("reference", first.time, _signal(first, "yd")))
    rows = []
    for cname, t, y in curves:
        info = _step_info(y, t, final_value, settling_threshold, rise_limits)
        rows.append(
            {
                "controller": cname,
                "rise_time": float(info["RiseTime"]),
                "settling_time": float(info["SettlingTime"]),
                "overshoot": float(info["Overshoot"]),
                "undershoot": float(info["Undershoot"]),
                "peak": float(info["Peak"]),
                "peak_time": float(info["PeakTime"]),
                "steady_state_error": float(abs(y[-1] - final_value)),
            }
        )
    return pd.DataFrame(rows)


def _step_info(y, t, final_value, settling_threshold, rise_limits) -> dict:
    """:func:`control.step_info` on data, with ``inf`` for times never reached.

    python-control fails on a response that never reaches the upper rise
    limit and returns NaN for one that has not settled at the last sample.
    """
    sign = np.sign(final_value)
    if np.any(sign * (y - rise_limits[1] * final_value) >= 0):
        info = ct.step_info(
            y,
            t,
            final_output=final_value,
            SettlingTimeThreshold=settling_threshold,
            RiseTimeLimits=rise_limits,
        )
        # python-control reports an unsettled response as NaN.
        if math.isnan(info["SettlingTime"]):
            info["SettlingTime"] = math.inf
        return info
    k = int(np.argmax(np.abs(y)))
    return {
        "RiseTime": math.inf,
        "SettlingTime": math.inf,
        "Overshoot": 0.0,
        "Undershoot": max(0.0, -100.0 * float(np.min(sign * y)) / abs(final_value)),
        "Peak": float(abs(y[k])),
        "PeakTime": float(t[k]),
    }


def _markdown(table, digits: int = 4) -> str:
    cols = list(table.columns)

    def fmt(v):
        if isinstance(v, float | np.floating):
            return "nan" if math.isnan(v) else f"{v:.{digits}g}"
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for rec in table.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v) for v in rec) + " |")
    return "\n".join(lines)


def _design_notes(controllers) -> list[str]:
    notes = []
    for cname, ctrl in controllers.items():
        kind = getattr(ctrl, "kind", None)
        if kind == "pid":
            gm, pm, _, wc = ctrl.margins
            notes.append(
                f"- {cname}: kp = {ctrl.kp:.4g}, ki = {ctrl.ki:.4g}, kd = "
                f"{ctrl.kd:.4g}, tf = {ctrl.tf:.3g} s; crossover {wc:.3g} rad/s, "
                f"phase margin {pm:.3g} deg, gain margin {gm:.3g}"
            )
        elif kind == "lqr":
            gains = ", ".join(f"{k:.4g}" for k in np.ravel(ctrl.K))
            slowest = float(np.max(ctrl.poles.real))
            notes.append(
                f"- {cname}: K = [{gains}] (integral gain last), feed-forward "
                f"{ctrl.feedforward}, slowest closed-loop pole real part "
                f"{slowest:.3g}"
            )
    return notes


def _run_cli(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenarios = default_scenarios(quick=args.quick)
    rate = 50.0 if args.quick else 100.0
    responses: dict = {}
    controllers = default_controllers()
    table = compare(
        controllers,
        scenarios,
        samples_per_second=rate,
        backend=args.backend,
        plot_dir=out,
        responses=responses,
        progress=True,
    )
    table.to_csv(out / "comparison.csv", index=False)
    step = next(s for s in scenarios if s.name == "step")
    steps = step_table(
        {c: r for (c, s), r in responses.items() if s == "step"}, step.step
    )
    steps.to_csv(out / "step_info.csv", index=False)
    lines = [
        "# Comparative tracking study",
        "",
        "Plant: flexible-joint manipulator (Table 1), output y1 = x1 + x3. "
        f"Controllers: ZD/ZGD/GD (lambda = {LAMBDA:g}, eta = {ETA:g}), PID and "
        "LQR designed on the linearization at the origin. The plant starts at "
        "rest in x = 0. Metrics over the whole run (iae, ise, itae, energy_u, "
        "peak_u) and after t_final/2 (max_error, rms_residual); settling_time "
        "to |e| <= 1e-3; u is the controller's command (before the saturation "
        f"block). Backend: {args.backend}.",
        "",
        "## Linear designs",
        "",
        *_design_notes(controllers),
        "",
        "## Scenarios",
        "",
        *[f"- `{s.name}` ({s.t_final:g} s): {s.description}" for s in scenarios],
        "",
        "## Metrics",
        "",
        _markdown(table.drop(columns=["wall_time"])),
        "",
        f"## Step response ({step.step:g} rad smooth step)",
        "",
        _markdown(steps),
        "",
    ]
    (out / "comparison.md").write_text("\n".join(lines))
    print(_markdown(table))
    print()
    print(_markdown(steps))
    print(f"\nwrote {out / 'comparison.csv'}, comparison.md, step_info.csv and PNGs")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Set up the ``zdcontrol compare`` sub-command.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The sub-command's parser.

    Returns
    -------
    None
        The arguments and the ``run`` default are added to ``parser``.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="zdcontrol compare")
    >>> add_arguments(parser)
    >>> args = parser.parse_args(["--out", "results", "--quick"])
    >>> args.out, args.quick, args.backend in BACKENDS, callable(args.run)
    ('results', True, True, True)
    """
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument(
        "--quick", action="store_true", help="6 s horizons, 50 samples/s"
    )
    parser.add_argument(
        "--backend",
        default=_default_backend(),
        choices=BACKENDS,
        help="simulation backend (default: %(default)s)",
    )
    parser.set_defaults(run=_run_cli)
