"""Tracking-performance metrics of a simulated loop."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from scipy.integrate import trapezoid

from ..base.validation import check_real, check_real_array
from ..exceptions import ArgumentError, ArgumentTypeError
from .checks import check_response, check_window

__all__ = [
    "TrackingMetrics",
    "convergence_time",
    "per_output_metrics",
    "tracking_metrics",
]


@dataclass(frozen=True)
class TrackingMetrics:
    """Scalar figures of merit of one tracking run.

    Computed by :func:`tracking_metrics`. Each parameter is kept as the
    attribute of the same name.

    Parameters
    ----------
    iae, ise, itae : float
        Integrals of ``|e|``, ``e^2`` and ``t |e|`` over the whole run.
    max_error : float
        ``max |e|`` for ``t >= t_transient``.
    rms_residual : float
        Root mean square of ``e`` for ``t >= t_transient`` (time-weighted).
    settling_time : float
        First time after which ``|e| <= tol`` until the end (``inf`` if the
        error never settles).
    peak_u : float
        ``max |u|`` over the run.
    energy_u : float
        Integral of ``u^2`` over the run.
    finished : bool, default True
        Whether the run reached its final time.

    Examples
    --------
    For ``e = exp(-t)`` and ``u = 1`` on ``[0, 10]``: IAE ``1 - exp(-10)``,
    ISE ``(1 - exp(-20)) / 2``, settling time ``ln 1000`` for ``tol = 1e-3``:

    >>> import numpy as np, control as ct, zdcontrol as zd
    >>> t = np.linspace(0, 10, 10001)
    >>> resp = ct.TimeResponseData(t, np.vstack([np.exp(-t), 1 + 0 * t]),
    ...                            output_labels=["e", "u"], issiso=False)
    >>> m = zd.tracking_metrics(resp, t_transient=5.0)
    >>> isinstance(m, zd.TrackingMetrics), m.finished
    (True, True)
    >>> round(m.iae, 4), round(m.ise, 4), round(m.settling_time, 2)
    (1.0, 0.5, 6.91)
    >>> round(m.peak_u, 6), round(m.energy_u, 6), sorted(m.as_dict())[:3]
    (1.0, 10.0, ['energy_u', 'finished', 'iae'])
    """

    iae: float
    ise: float
    itae: float
    max_error: float
    rms_residual: float
    settling_time: float
    peak_u: float
    energy_u: float
    finished: bool = True

    def as_dict(self) -> dict:
        """The metrics as a plain dictionary.

        Returns
        -------
        dict
        """
        return asdict(self)


def _signal(response, name, what: str = "signal") -> np.ndarray:
    if not isinstance(name, str):
        raise ArgumentTypeError(
            f"{what} must be an output name (a string), got {type(name).__name__}"
        )
    labels = list(response.output_labels)
    if name not in labels:
        raise ArgumentError(
            f"response has no output {name!r}; outputs are {labels} (pass "
            f"{what}= with the name of the signal)"
        )
    outputs = np.asarray(response.outputs)
    return outputs.reshape(len(labels), -1)[labels.index(name)]


def convergence_time(time, error, tol: float) -> float:
    """First time after which ``|error| <= tol`` holds until the end.

    Parameters
    ----------
    time : array_like
        Sample times.
    error : array_like
        Error samples.
    tol : float
        Threshold, > 0.

    Returns
    -------
    float
        The time, or ``inf`` when the last sample is above ``tol``.

    Raises
    ------
    ArgumentTypeError
        If an argument is not numeric.
    ArgumentError
        If ``tol`` is not finite and > 0, the arrays are empty, of different
        lengths or not finite, or the times do not increase.

    Examples
    --------
    >>> convergence_time([0, 1, 2, 3], [1.0, 0.5, 0.01, 0.001], 0.1)
    2.0
    """
    tol = check_real(tol, "tol", low=0, low_open=True)
    time = check_real_array(time, "time", ndim=1)
    error = check_real_array(error, "error", ndim=1)
    if time.size == 0 or time.size != error.size:
        raise ArgumentError(
            f"time and error must be non-empty and of the same length, got "
            f"{time.size} and {error.size} samples"
        )
    if np.any(np.diff(time) <= 0):
        raise ArgumentError(
            "time must increase strictly (the samples of one run, in order); sort "
            "the samples or drop the repeated times"
        )
    above = np.flatnonzero(np.abs(error) > tol)
    if above.size == 0:
        return float(time[0])
    if above[-1] == time.size - 1:
        return float("inf")
    return float(time[above[-1] + 1])


def tracking_metrics(
    response,
    t_transient: float = 0.0,
    tol: float = 1e-3,
    error: str = "e",
    control: str = "u",
    t_final: float | None = None,
) -> TrackingMetrics:
    """Compute the usual tracking metrics of a time response.

    Parameters
    ----------
    response : control.TimeResponseData
        A response with outputs named ``e`` and ``u`` (as returned by
        :func:`~zdcontrol.simulate` on a :func:`~zdcontrol.closed_loop`).
    t_transient : float, default 0.0
        Start of the steady-state window for ``max_error`` and
        ``rms_residual``.
    tol : float, default 1e-3
        Threshold of the settling (convergence) time.
    error, control : str
        Output names of the tracking error and the control input.
    t_final : float, optional
        The intended final time; when given, ``finished`` is whether the
        response reached it.

    Returns
    -------
    TrackingMetrics

    Raises
    ------
    ArgumentTypeError
        If ``response`` is not a time response or an argument has the wrong
        type.
    ArgumentError
        If the response has no samples, the signals are missing,
        ``t_transient`` lies beyond the last sample or after ``t_final``,
        ``tol`` is not finite and > 0, or the samples are not finite.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 10, 10001)
    >>> resp = ct.TimeResponseData(t, np.vstack([np.exp(-t), 0 * t]),
    ...                            output_labels=["e", "u"], issiso=False)
    >>> round(tracking_metrics(resp).iae, 4)
    1.0
    """
    check_response(response)
    t_transient, t_final = check_window(t_transient, t_final)
    tol = check_real(tol, "tol", low=0, low_open=True)
    t = np.asarray(response.time, dtype=float).reshape(-1)
    e = _signal(response, error, "error")
    u = _signal(response, control, "control")
    bad = ~(np.isfinite(e) & np.isfinite(u))
    if np.any(bad):
        raise ArgumentError(
            f"the response has non-finite {error!r} or {control!r} samples from "
            f"t = {t[np.argmax(bad)]:.6g}; compute the metrics of the finite part "
            "(a run that diverged should be reported as such)"
        )
    window = t >= t_transient
    if not window.any():
        raise ArgumentError(
            f"t_transient = {t_transient} is after the last sample t = {t[-1]}; "
            "choose a start of the steady-state window inside the run"
        )
    tw, ew = t[window], e[window]
    if tw.size > 1:
        rms = float(np.sqrt(trapezoid(ew**2, tw) / (tw[-1] - tw[0])))
    else:
        rms = float(abs(ew[0]))
    finished = True if t_final is None else bool(t[-1] >= t_final - 1e-12)
    return TrackingMetrics(
        iae=float(trapezoid(np.abs(e), t)),
        ise=float(trapezoid(e**2, t)),
        itae=float(trapezoid(t * np.abs(e), t)),
        max_error=float(np.max(np.abs(ew))),
        rms_residual=rms,
        settling_time=convergence_time(t, e, tol),
        peak_u=float(np.max(np.abs(u))),
        energy_u=float(trapezoid(u**2, t)),
        finished=finished,
    )


def per_output_metrics(
    response,
    controls: Sequence[str],
    t_transient: float = 0.0,
    tol: float = 1e-3,
    t_final: float | None = None,
) -> dict[str, TrackingMetrics]:
    """:func:`tracking_metrics` of each output of a loop with several outputs.

    The errors are the loop outputs ``e1, e2, ...`` (see
    :mod:`zdcontrol.model.structure`), paired in order with ``controls``.

    Parameters
    ----------
    response : control.TimeResponseData
        A response of a loop with several outputs.
    controls : sequence of str
        One control signal per output, e.g. ``["tau1", "tau2"]`` (the input
        that drives joint ``i``).
    t_transient, tol, t_final
        As :func:`tracking_metrics`.

    Returns
    -------
    dict of str to TrackingMetrics
        Keyed by error name.

    Raises
    ------
    ArgumentError
        If the response has no ``e1`` or the counts differ.
    ArgumentTypeError
        If ``controls`` is not a sequence of names.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> t = np.linspace(0, 10, 10001)
    >>> resp = ct.TimeResponseData(t, np.vstack([np.exp(-t), 2 * np.exp(-t), 0 * t,
    ...     0 * t]), output_labels=["e1", "e2", "u1", "u2"], issiso=False)
    >>> {k: round(m.iae, 3) for k, m in per_output_metrics(resp, ["u1", "u2"]).items()}
    {'e1': 1.0, 'e2': 2.0}
    """
    if isinstance(controls, str) or not isinstance(controls, Sequence):
        raise ArgumentTypeError(
            f"controls must be a list of signal names, got {type(controls).__name__}"
        )
    labels = list(getattr(response, "output_labels", []))
    errors: list[str] = []
    while f"e{len(errors) + 1}" in labels:
        errors.append(f"e{len(errors) + 1}")
    if not errors:
        raise ArgumentError(
            f"the response has no output e1 (outputs {labels}); per_output_metrics "
            "is for loops with several outputs (use tracking_metrics for one)"
        )
    if len(controls) != len(errors):
        raise ArgumentError(
            f"the response has {len(errors)} errors {errors} but {len(controls)} "
            "controls were given; give one control name per output"
        )
    return {
        e: tracking_metrics(response, t_transient, tol, e, c, t_final)
        for e, c in zip(errors, controls, strict=True)
    }
