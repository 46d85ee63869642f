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

:func:`step_table` gives the ``control.step_info`` figures of the responses
to a smooth step, :func:`overlay_plot` one figure per scenario and
:func:`markdown_table` a table as Markdown. The study is generic: the
controllers, scenarios and plant are arguments. The flexible-joint study of
``zdcontrol compare`` is an application of it, in :mod:`zdcontrol.paper`.
"""

from __future__ import annotations

import math
import numbers
import re
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import control as ct
import numpy as np
import sympy as sp

from ..base.files import OutputDirectory, output_directory
from ..base.validation import check_choice, check_int, check_real, override_values
from ..blocks.loop import closed_loop
from ..blocks.observers import extended_observer
from ..blocks.reference import reference, smooth_step
from ..blocks.sampled import METHODS, sampled
from ..blocks.saturation import saturation
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    MissingDependencyError,
    ModelError,
    ReferenceSignalError,
)
from ..model.base import Model
from ..sim.hybrid import simulate_sampled
from ..sim.options import Method
from ..sim.simulate import simulate
from ..symbolic.iosys import SymbolicIOSystem
from ..symbolic.signals import signal_index
from .metrics import _signal, tracking_metrics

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


def _pandas():
    try:
        import pandas as pd
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingDependencyError(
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
    path : str, sympy.Expr or sequence of them, optional
        Desired path ``y_d(t)``; for a plant with several outputs one path
        per output (a tuple ``(path1, path2, ...)``, see :attr:`paths`).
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
        Plant parameter overrides by name (the controllers keep their design
        model), for model-mismatch studies; :func:`compare` checks the names
        against the plant before running.
    noise_std : float, default 0.0
        Standard deviation of white Gaussian noise added to every signal the
        controller measures, sampled on the time grid (seeded).
    disturbance : float or sequence of float, default 0.0
        Amplitude of a step input disturbance added to ``u`` at the plant;
        for a plant with several inputs one amplitude per input (added to
        the loop inputs ``d[0] .. d[m-1]``, e.g. joint torques).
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
    sample_time : float, optional
        Sample period ``T`` (s) of a sampled-data run: the controller is
        sampled (:func:`~zdcontrol.digital.sampled`) and the loop run by
        :func:`~zdcontrol.digital.simulate_sampled` instead of a continuous
        :func:`~zdcontrol.closed_loop`; ``noise_std`` is then added to the
        measured signals at each sample. None (default): continuous.
    hold : {"zoh", "euler", "taylor"}, default "zoh"
        The sampled controller's hold rule (sampled-data runs only).
    encoder_counts : int, optional
        Encoder counts per revolution: the measured angles are quantized to
        ``2 pi / encoder_counts`` (sampled-data runs only).
    measured : sequence of str, optional
        The measured plant states, e.g. ``("x1", "x3")``, which the
        quantization and the noise act on (sampled-data runs only; default:
        the states the output depends on, ``x1`` and ``x3`` for the flexible
        joint). Without an observer the controller reads the other states
        exactly.
    observer : bool, default False
        Estimate the full state from ``measured`` with
        :func:`~zdcontrol.digital.extended_observer` (sampled-data runs
        only).
    delay : {0, 1}, default 0
        One-sample computation delay (sampled-data runs only).
    initial_state : mapping of str to float, optional
        The loop's initial state by name (plant states, e.g. a robot's joint
        positions; see :func:`~zdcontrol.initial_state`); default zeros
        (continuous runs only).

    Raises
    ------
    ModelError
        For a name that is not an identifier, both or neither of ``path`` and
        ``step``, an empty sequence of paths, a ``t_final`` that is not > 0,
        a negative ``noise_std``, a ``saturation`` that is not > 0 or a
        disturbance that is not finite.
    ArgumentError, ArgumentTypeError
        For a ``sample_time`` that is not finite and > 0, an unknown
        ``hold``, ``encoder_counts`` that is not an integer >= 1, a
        ``delay`` other than 0 or 1, or sampled-data options (``hold``,
        ``encoder_counts``, ``measured``, ``observer``, ``delay``) without a
        ``sample_time``.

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

    Two paths, for a plant with two outputs, and a torque on the second input:

    >>> arm = Scenario("arm", path=("0.5*sin(t)", "0.3"), disturbance=(0.0, 2.0))
    >>> arm.paths, arm.disturbances
    (('0.5*sin(t)', '0.3'), (0.0, 2.0))
    >>> arm.reference([2, 0]).output_labels
    ['yd1[0]', 'yd1[1]', 'yd1[2]', 'yd2[0]']

    A sampled-data scenario: 1 kHz, angles from 4096-count encoders, an
    observer for the velocities:

    >>> enc = Scenario("enc", "sin(t)", sample_time=1e-3, encoder_counts=4096,
    ...                measured=["x1", "x3"], observer=True)
    >>> enc.sampled, enc.measured
    (True, ('x1', 'x3'))
    """

    name: str
    path: str | sp.Expr | Sequence[str | sp.Expr] | None = None
    t_final: float = 20.0
    step: float | None = None
    step_rate: float = 2.0
    step_order: int = 4
    plant_params: Mapping[str, float] | None = field(default=None)
    noise_std: float = 0.0
    disturbance: float | Sequence[float] = 0.0
    disturbance_time: float = 0.0
    saturation: float | None = None
    t_transient: float | None = None
    seed: int = 0
    description: str = ""
    sample_time: float | None = None
    hold: Literal["zoh", "euler", "taylor"] = "zoh"
    encoder_counts: int | None = None
    measured: Sequence[str] | None = None
    observer: bool = False
    delay: int = 0
    initial_state: Mapping[str, float] | None = None

    def __post_init__(self):
        if not self.name or not self.name.replace("_", "").replace("-", "").isalnum():
            raise ModelError(
                f"a scenario name must be a non-empty identifier, got {self.name!r}"
            )
        if (self.path is None) == (self.step is None):
            raise ModelError(f"scenario {self.name}: give exactly one of path, step")
        if isinstance(self.path, Sequence) and not isinstance(self.path, str):
            if not self.path:
                raise ModelError(
                    f"scenario {self.name}: path is an empty sequence; give one "
                    "path per plant output"
                )
            object.__setattr__(self, "path", tuple(self.path))
        if isinstance(self.disturbance, Sequence):
            object.__setattr__(self, "disturbance", tuple(self.disturbance))
        if not all(
            isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
            for v in self.disturbances
        ):
            raise ModelError(
                f"scenario {self.name}: disturbance must be a finite number or a "
                f"sequence of finite numbers (one per plant input), got "
                f"{self.disturbance!r}"
            )
        if not (math.isfinite(self.t_final) and self.t_final > 0):
            raise ModelError(f"scenario {self.name}: t_final must be > 0")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ModelError(f"scenario {self.name}: noise_std must be >= 0")
        if self.saturation is not None and not self.saturation > 0:
            raise ModelError(f"scenario {self.name}: saturation must be > 0")
        self._check_sampling()

    def _check_sampling(self) -> None:
        where = f"scenario {self.name}"
        if self.initial_state is not None and not isinstance(
            self.initial_state, Mapping
        ):
            raise ArgumentTypeError(
                f"{where}: initial_state must map state names to values, got "
                f"{type(self.initial_state).__name__}"
            )
        if self.measured is not None:
            if isinstance(self.measured, str) or not all(
                isinstance(m, str) for m in self.measured
            ):
                raise ArgumentTypeError(
                    f"{where}: measured must be a sequence of state names, e.g. "
                    f"('x1', 'x3'), got {self.measured!r}"
                )
            object.__setattr__(self, "measured", tuple(self.measured))
        if self.sample_time is None:
            options = {
                "hold": self.hold != "zoh",
                "encoder_counts": self.encoder_counts is not None,
                "measured": self.measured is not None,
                "observer": bool(self.observer),
                "delay": self.delay != 0,
            }
            given = [k for k, v in options.items() if v]
            if given:
                raise ArgumentError(
                    f"{where}: {', '.join(given)} describe a sampled-data run; "
                    "give sample_time too (or drop them)"
                )
            return
        if self.initial_state is not None:
            raise ArgumentError(
                f"{where}: initial_state is for continuous runs; a sampled-data run "
                "starts at zero (drop initial_state or sample_time)"
            )
        check_real(self.sample_time, f"{where}: sample_time", low=0.0, low_open=True)
        check_choice(self.hold, f"{where}: hold", METHODS)
        if self.encoder_counts is not None:
            check_int(self.encoder_counts, f"{where}: encoder_counts", low=1)
        if check_int(self.delay, f"{where}: delay", low=0) > 1:
            raise ArgumentError(
                f"{where}: delay must be 0 or 1 (samples), got {self.delay}"
            )
        if not isinstance(self.observer, bool):
            raise ArgumentTypeError(
                f"{where}: observer must be True or False, got {self.observer!r}"
            )

    @property
    def sampled(self) -> bool:
        """Whether this is a sampled-data scenario (``sample_time`` given)."""
        return self.sample_time is not None

    @property
    def paths(self) -> tuple:
        """The desired paths, one per output (a 1-tuple for one output).

        Returns
        -------
        tuple
            Empty for a smooth-step scenario.
        """
        if self.path is None:
            return ()
        return self.path if isinstance(self.path, tuple) else (self.path,)

    @property
    def disturbances(self) -> tuple[float, ...]:
        """The disturbance amplitudes as a tuple (one entry for a number).

        Returns
        -------
        tuple of float
        """
        d = self.disturbance
        return d if isinstance(d, tuple) else (d,)

    @property
    def transient(self) -> float:
        """Start of the steady-state window (``t_transient`` or ``t_final/2``)."""
        return self.t_final / 2 if self.t_transient is None else self.t_transient

    def reference(self, order: int | Sequence[int]) -> SymbolicIOSystem:
        """The reference block of this scenario, with derivatives up to ``order``.

        Parameters
        ----------
        order : int or sequence of int
            Highest derivative the controller reads (one per path when the
            scenario has several paths).

        Returns
        -------
        SymbolicIOSystem

        Raises
        ------
        ReferenceSignalError
            If a smooth-step scenario is asked for more derivatives than its
            ``step_order``.
        """
        if isinstance(self.path, tuple):
            return reference(list(self.path), order)
        if self.step is None:
            return reference(self.path, order)
        highest = order if isinstance(order, int) else max(order, default=0)
        if highest > self.step_order:
            raise ReferenceSignalError(
                f"scenario {self.name}: the smooth step is {self.step_order} times "
                f"smoothly differentiable at t = 0, the controller reads {highest} "
                "derivatives; raise step_order"
            )
        path = smooth_step(self.step, self.step_order, self.step_rate).path
        return reference(path, order)


def _reference_order(controller, p: int = 1) -> int | list[int]:
    if p == 1:
        orders = [signal_index(lab) for lab in controller.input_labels]
        return max((k for k in orders if k is not None), default=0)
    return [
        max(
            (
                k
                for k in (
                    signal_index(lab, f"yd{i}") for lab in controller.input_labels
                )
                if k is not None
            ),
            default=0,
        )
        for i in range(1, p + 1)
    ]


def _check_scenario(scenario: Scenario, plant) -> None:
    """Refuse a scenario that does not fit the plant, before anything runs."""
    p, m = plant.noutputs, plant.ninputs
    where = f"scenario {scenario.name}"
    if scenario.path is not None and len(scenario.paths) != p:
        raise ModelError(
            f"{where} gives {len(scenario.paths)} path(s) for a plant with {p} "
            f"output(s) {list(plant.output_names)}; give one path per output"
        )
    if p > 1 or m > 1:
        if scenario.step is not None:
            raise ModelError(
                f"{where}: a smooth step is a single-output reference; for a plant "
                "with several outputs give one path per output"
            )
        if scenario.noise_std > 0 or scenario.saturation is not None:
            raise ModelError(
                f"{where}: noise_std and saturation are single-signal options; a "
                "plant with several inputs or outputs takes paths, plant_params "
                "and disturbance"
            )
    if scenario.sampled:
        if p > 1 or m > 1:
            raise ModelError(
                f"{where}: a sampled-data scenario (sample_time) runs "
                "simulate_sampled, which takes a single-input, single-output "
                "plant; drop sample_time for this plant"
            )
        if any(scenario.disturbances):
            raise ModelError(
                f"{where}: a sampled-data scenario (sample_time) has no input "
                "disturbance; drop disturbance or sample_time"
            )
        unknown = [s for s in scenario.measured or () if s not in plant.state_names]
        if unknown:
            raise ArgumentError(
                f"{where}: unknown measured state(s) {unknown}; the plant's states "
                f"are {list(plant.state_names)}"
            )
    d = scenario.disturbances
    if any(d) and len(d) != m:
        raise ModelError(
            f"{where} gives {len(d)} disturbance amplitude(s) for a plant with "
            f"{m} input(s) {list(plant.inputs)}; give one per input"
        )
    if scenario.plant_params:
        override_values(
            plant.param_values, scenario.plant_params, f"the parameters of {where}"
        )


def _inputs(loop, scenario: Scenario, timepts: np.ndarray) -> dict:
    inputs = {}
    amplitudes = scenario.disturbances
    if any(amplitudes):
        names = (
            ["d"]
            if "d" in loop.input_labels
            else [f"d[{j}]" for j in range(len(amplitudes))]
        )
        step = timepts >= scenario.disturbance_time
        for name, value in zip(names, amplitudes, strict=True):
            inputs[name] = np.where(step, value, 0.0)
    noise = [lab for lab in loop.input_labels if lab.startswith("n[")]
    if noise:
        rng = np.random.default_rng(scenario.seed)
        values = rng.normal(0.0, scenario.noise_std, (len(noise), timepts.size))
        inputs.update(zip(noise, values, strict=True))
    return inputs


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
    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4))
    >>> resp = run_loop(loop, np.linspace(0, 1, 101), backend="control")
    >>> resp.outcome
    RunOutcome(status='ok', t_stop=1.0, message='', error=None)
    >>> unstable = zd.closed_loop(plant, zd.pid_controller(plant, kp=300, ki=0, kd=0),
    ...                           zd.reference("sin(t)", 0))
    >>> resp = run_loop(unstable, np.linspace(0, 2, 201), backend="control")
    >>> resp.outcome.status, bool(resp.time[-1] < 2.0)
    ('diverged', True)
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
    scenarios = list(scenarios)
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


def overlay_plot(
    responses: Mapping[str, ct.TimeResponseData | None],
    scenario,
    notes: Mapping[str, str] | None = None,
    controls: Sequence[str] | None = None,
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
    controls : sequence of str, optional
        For responses of a loop with several outputs (errors ``e1 .. ep``):
        the command names (default: the ``p`` loop outputs after ``ep``, the
        commands of a square plant); input ``j`` is drawn under output
        ``j``, and any inputs beyond the ``p``-th under the last output.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing the time axis: ``y`` with the desired
        path, ``|e|`` on a log scale (floored at 1e-12), and the controller's
        command ``u`` (before any actuator block); for several outputs, one
        such column per output.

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
    drawn = {c: r for c, r in responses.items() if r is not None and c not in notes}
    first = next(iter(drawn.values()), None)
    labels = [] if first is None else list(first.output_labels)
    p = 1
    while f"e{p + 1}" in labels:
        p += 1
    if "e1" not in labels:
        p = 0
    fig = Figure(figsize=(8 if p < 2 else 5 * p, 8), layout="constrained")
    axes = np.asarray(fig.subplots(3, max(p, 1), sharex=True, squeeze=False))
    columns = [("y", "yd", "e", "u")] if p == 0 else _mimo_signals(labels, p, controls)
    for col, (y, yd, e, u) in enumerate(columns):
        ax_y, ax_e, ax_u = axes[:, col]
        for k, (cname, resp) in enumerate(drawn.items()):
            t = resp.time
            if k == 0:
                desired = f"desired {_tex(yd)}"
                ax_y.plot(t, _signal(resp, yd), "k--", lw=1.5, label=desired)
            (line,) = ax_y.plot(t, _signal(resp, y), lw=1.2, label=cname)
            color = line.get_color()
            err = np.maximum(np.abs(_signal(resp, e)), 1e-12)
            ax_e.semilogy(t, err, lw=1.2, color=color)
            for name_u in u if isinstance(u, list) else [u]:
                ax_u.plot(t, _signal(resp, name_u), lw=1.2, color=color)
        error = f"tracking error ${_tex(e, dollars=False)}$"
        if p == 0:
            ax_y.set_ylabel("output $y$ (rad)")
            ax_e.set_ylabel(f"{error} (rad)")
            ax_u.set_ylabel("controller command $u$ (V)")
        else:
            ax_y.set_ylabel(f"output {_tex(y)}")
            ax_e.set_ylabel(error)
            ax_u.set_ylabel("command " + ", ".join(_tex(c) for c in u))
        ax_u.set_xlabel("time $t$ (s)")
        for ax in (ax_y, ax_e, ax_u):
            ax.grid(True, alpha=0.3)
        if drawn:
            ax_y.legend(loc="best", fontsize="small")
    title = text or f"scenario {name}"
    if notes:
        title += "\nnot drawn: " + "; ".join(f"{c} ({n})" for c, n in notes.items())
    fig.suptitle(title)
    return fig


#: Signal names spelled as Greek letters in the labels (``tau1`` is tau_1).
_GREEK = frozenset(
    "alpha beta gamma delta epsilon eta theta lambda mu nu xi rho sigma tau phi "
    "chi psi omega".split()
)


def _tex(name: str, *, dollars: bool = True) -> str:
    """A signal name in mathtext: ``yd1`` is y_{1d}, ``tau2`` is tau_2.

    An error ``e`` or ``e<i>`` reads ``|e_i| = |y_i - y_{id}|``
    (``dollars=False`` gives the formula without its dollar signs). Names of
    another shape are returned as they are.
    """
    match = re.fullmatch(r"([A-Za-z]+?)(d?)(\d*)", name)
    if match is None:
        return name
    base, desired, index = match.groups()
    if base == "e" and not desired:
        inner = f"|{_symbol('e', index)}| = |{_symbol('y', index)} - "
        inner += f"{_symbol('y', index + 'd')}|"
    else:
        inner = _symbol(base, index + desired)
    return f"${inner}$" if dollars else inner


def _symbol(base: str, sub: str) -> str:
    if base in _GREEK:
        base = "\\" + base
    elif len(base) > 1:
        base = f"\\mathrm{{{base}}}"
    return f"{base}_{{{sub}}}" if sub else base


def _mimo_signals(labels: list[str], p: int, controls) -> list[tuple]:
    """Per output ``i``: its name, ``yd<i>``, ``e<i>`` and the commands drawn."""
    yd_at = labels.index("yd1")
    outputs = labels[yd_at - p : yd_at]
    commands = list(controls) if controls else labels[yd_at + 2 * p : yd_at + 3 * p]
    return [
        (outputs[i - 1], f"yd{i}", f"e{i}", _commands(commands, i, p))
        for i in range(1, p + 1)
    ]


def _commands(commands: list[str], i: int, p: int) -> list[str]:
    return commands[i - 1 : i] if i < p else commands[p - 1 :]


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


def markdown_table(table, digits: int = 4) -> str:
    """A table as Markdown, floats with ``digits`` significant digits.

    Parameters
    ----------
    table : pandas.DataFrame
        The table (e.g. from :func:`compare` or :func:`step_table`).
    digits : int, default 4
        Significant digits of the floats; NaN is written ``nan``.

    Returns
    -------
    str
        A header row, a separator row and one row per record.

    Examples
    --------
    >>> import pandas as pd
    >>> print(markdown_table(pd.DataFrame({"name": ["a"], "x": [1 / 3]}), 2))
    | name | x |
    |---|---|
    | a | 0.33 |
    """
    cols = list(table.columns)

    def fmt(v):
        if isinstance(v, float | np.floating):
            return "nan" if math.isnan(v) else f"{v:.{digits}g}"
        return str(v)

    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for rec in table.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(v) for v in rec) + " |")
    return "\n".join(lines)
