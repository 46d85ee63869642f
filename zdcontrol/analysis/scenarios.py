"""The test conditions of a comparative study: :class:`Scenario`.

A scenario is a reference (a path or a smooth step), a horizon, and what
disturbs the loop: an input disturbance, measurement noise, an actuator limit,
other plant parameters, or a sampled-data controller (sample time, hold,
delay, encoder, observer). This module holds the scenario, the checks that it
fits a plant before anything runs, and the loop inputs it gives.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import sympy as sp

from ..base.validation import check_choice, check_int, check_real, override_values
from ..blocks.reference import reference, smooth_step
from ..blocks.sampled import METHODS
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ModelError,
    ReferenceSignalError,
)
from ..symbolic.iosys import SymbolicIOSystem
from ..symbolic.signals import signal_index

__all__ = ["Scenario"]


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
        if self.t_transient is not None and not (
            isinstance(self.t_transient, numbers.Real)
            and 0 <= self.t_transient <= self.t_final
        ):
            raise ModelError(
                f"scenario {self.name}: the metrics window [t_transient, t_final] "
                f"must lie in the run, got t_transient = {self.t_transient!r} for "
                f"t_final = {self.t_final}; choose 0 <= t_transient <= t_final"
            )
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
