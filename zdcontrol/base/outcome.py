"""How a run ends: :class:`RunOutcome`, the status codes, and the errors that end a run.

Every backend reports the end of a run with one of the codes of
:class:`Code` (the generated right-hand sides, the batch kernels and the
scipy driver use the same table, the way diffrax keeps one ``RESULTS``
table), and builds its singularity, divergence, non-finite and solver
errors here, so that one error kind has one wording.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..exceptions import (
    DivergenceError,
    SimulationError,
    SingularityError,
)
from .docstrings import shared

__all__ = [
    "RUNAWAY_GROWTH",
    "STATUSES",
    "Code",
    "RunOutcome",
    "RunStatus",
    "divergence_error",
    "format_state",
    "growth",
    "guard_holds",
    "nonfinite_error",
    "run_size",
    "runaway_error",
    "singularity_error",
    "solver_error",
    "status_of",
]

RunStatus = Literal["ok", "diverged", "singular", "solver failure"]


#: The four ways a run ends.
#:
#: ``"ok"``: the solver reached the last sample. ``"diverged"``: a state,
#: output or input left the divergence bound, or the state grew without
#: bound (:data:`RUNAWAY_GROWTH`) until the solver stopped. ``"singular"``:
#: a controller's law divided by (almost) zero. ``"solver failure"``: the integrator
#: stopped (step size too small, non-finite right-hand side, step limit).
STATUSES: tuple[str, ...] = ("ok", "diverged", "singular", "solver failure")


class Code(enum.IntEnum):
    """The status codes of a run, shared by every backend and kernel.

    ``OK``: the last sample was reached. ``DIVERGED``: a state (at a solver
    step) or an output (at a sample) left the divergence bound.
    ``SINGULAR``: a controller's guard tripped. ``NONFINITE``: a derivative,
    an output or a guard's value was not finite. ``STEP_FAILURE``: the step
    size fell below the round-off level of the time (or scipy's solver
    failed). ``STEP_CAP``: the step limit was reached. ``STIFF``: an explicit
    batch kernel found the run stiff (with ``method="auto"`` the run then
    goes to LSODA; it never ends a run).

    Examples
    --------
    >>> int(Code.SINGULAR), status_of(Code.STEP_CAP)
    (2, 'solver failure')
    """

    OK = 0
    DIVERGED = 1
    SINGULAR = 2
    NONFINITE = 3
    STEP_FAILURE = 4
    STEP_CAP = 5
    STIFF = 6


def status_of(code: int) -> RunStatus:
    """The :data:`STATUSES` entry of a code of :class:`Code`.

    Parameters
    ----------
    code : int
        A :class:`Code`.

    Returns
    -------
    str
        ``"ok"``, ``"diverged"``, ``"singular"`` or ``"solver failure"``.
    """
    if code == Code.OK:
        return "ok"
    if code == Code.DIVERGED:
        return "diverged"
    if code == Code.SINGULAR:
        return "singular"
    return "solver failure"


@dataclass(frozen=True)
class RunOutcome:
    """The end of one simulation run.

    Parameters
    ----------
    status : {"ok", "diverged", "singular", "solver failure"}
        How the run ended.
    t_stop : float
        The time the run stopped: the last sample time for ``"ok"``, else the
        time of the failure.
    message : str, default ""
        What happened, in words (empty for ``"ok"``).
    error : Exception or None, default None
        The zdcontrol exception describing the failure, when there is one.

    Examples
    --------
    >>> RunOutcome("ok", 20.0).ok
    True
    >>> RunOutcome("diverged", 2.98, "|u| > 1e3").ok
    False
    """

    status: RunStatus
    t_stop: float
    message: str = ""
    error: Exception | None = None

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}; one of {STATUSES}")

    @classmethod
    def from_error(cls, error: Exception) -> RunOutcome:
        """The outcome of a run stopped by a zdcontrol error.

        Parameters
        ----------
        error : Exception
            A :class:`~zdcontrol.SingularityError` ("singular"), a
            :class:`~zdcontrol.DivergenceError` ("diverged") or another
            :class:`~zdcontrol.SimulationError` ("solver failure"); its ``t``
            is the stop time (NaN when unknown).

        Returns
        -------
        RunOutcome

        Examples
        --------
        >>> from zdcontrol.exceptions import DivergenceError
        >>> RunOutcome.from_error(DivergenceError("|x1| > 1e3", t=2.5)).status
        'diverged'
        """
        status: RunStatus
        if isinstance(error, SingularityError):
            status = "singular"
        elif isinstance(error, DivergenceError):
            status = "diverged"
        else:
            status = "solver failure"
        t = getattr(error, "t", None)
        return cls(status, float("nan") if t is None else float(t), str(error), error)

    @property
    def ok(self) -> bool:
        """Whether the run reached its last sample (``status == "ok"``)."""
        return self.status == "ok"


def format_state(x) -> str:
    """A state vector for an error message (6 digits; "unknown" for None).

    Parameters
    ----------
    x : array_like or None
        The state.

    Returns
    -------
    str

    Examples
    --------
    >>> format_state([1.0, 0.5]), format_state(None)
    ('[1.  0.5]', 'unknown')
    """
    if x is None:
        return "unknown"
    return np.array2string(np.asarray(x, dtype=float), precision=6)


def divergence_error(name, label, value, t, x, bound) -> DivergenceError:
    """The error of a run whose signal ``label`` left the divergence bound.

    Parameters
    ----------
    name : str
        The loop's name.
    label : str
        The state or output.
    value : float
        Its value.
    t : float
        The time.
    x : array_like
        The loop state then.
    bound : float
        The divergence bound.

    Returns
    -------
    DivergenceError

    Examples
    --------
    >>> err = divergence_error("loop", "x1", 120.0, 4.6, [120.0], 100.0)
    >>> str(err).split(";")[0]
    'loop: |x1| = 120 exceeded the divergence bound 100 at t = 4.6 (x = [120.])'
    """
    return DivergenceError(
        f"{name}: |{label}| = {abs(value):.4g} exceeded the divergence bound "
        f"{bound:g} at t = {t:.6g} (x = {format_state(x)}); the loop diverges: "
        "check the gains and the initial state, or raise divergence_bound",
        t=t,
        x=x,
    )


#: A run that stops with its state this many times larger than its size at
#: the start (see :func:`run_size`) grew without bound: it diverged.
RUNAWAY_GROWTH = 1e3


def run_size(states) -> float:
    """The size of a run's state at its start (median ``max |x|``, first quarter).

    The samples reached (columns with a non-finite entry are skipped); their
    first quarter, the initial state included, is where a run that later
    grows without bound still has the size of its initial state and
    reference.

    Parameters
    ----------
    states : array_like
        ``(nstates, k)`` samples or one state ``(nstates,)``.

    Returns
    -------
    float
        NaN when no sample is finite.

    Examples
    --------
    >>> run_size([[1.0, 2.0, 3.0, 1e9], [0.0, -3.0, 0.0, 1e9]])
    1.0
    """
    X = np.asarray(states, dtype=float)
    X = X.reshape(X.shape[0], -1)
    if X.size == 0:
        return float("nan")
    X = X[:, np.all(np.isfinite(X), axis=0)]
    if X.shape[1] == 0:
        return float("nan")
    first = X[:, : max(1, X.shape[1] // 4)]
    return float(np.median(np.max(np.abs(first), axis=0)))


def growth(x, size: float) -> float:
    """How many times ``max |x|`` exceeds a run's size, when it grew without bound.

    Parameters
    ----------
    x : array_like
        The state where the run stopped.
    size : float
        The run's size at its start (:func:`run_size`); NaN or zero: unknown.

    Returns
    -------
    float
        ``max |x| / size`` when it exceeds :data:`RUNAWAY_GROWTH` (inf for an
        infinite state), else 0.

    Examples
    --------
    >>> growth([2e4, 1.0], 1.0), growth([5.0, 1.0], 1.0)
    (20000.0, 0.0)
    """
    values = np.abs(np.asarray(x, dtype=float).reshape(-1))
    if not (size > 0) or values.size == 0 or np.any(np.isnan(values)):
        return 0.0
    ratio = float(np.max(values)) / size
    return ratio if ratio > RUNAWAY_GROWTH else 0.0


# The last parameter and the return value of the errors that may be a
# divergence.
_RUNAWAY = """size : float, default nan
    The run's size at its start (:func:`run_size`): a state far beyond it
    makes the error a :class:`~zdcontrol.DivergenceError` (no method helps).

Returns
-------
SimulationError
    A :class:`~zdcontrol.DivergenceError` when the state grew without bound."""


def runaway_error(name: str, event: str, t: float, x, factor: float) -> DivergenceError:
    """The error of a run whose state grew without bound (no divergence bound set).

    Parameters
    ----------
    name : str
        The loop's name.
    event : str
        What stopped the run ("the solver reached its step limit"...).
    t : float
        The time.
    x : array_like
        The state there.
    factor : float
        Its growth (:func:`growth`).

    Returns
    -------
    DivergenceError

    Examples
    --------
    >>> err = runaway_error("loop", "the step size collapsed", 3.6, [2e4], 2e4)
    >>> str(err).split(";")[0]
    'loop: the state grew without bound (2e+04 times its size at the start) and \
the step size collapsed at t = 3.6 (x = [20000.])'
    """
    times = (
        "to infinity"
        if math.isinf(factor)
        else f"{factor:.3g} times its size at the start"
    )
    return DivergenceError(
        f"{name}: the state grew without bound ({times}) and {event} "
        f"at t = {t:.6g} (x = {format_state(x)}); the loop diverges, whatever the "
        "integration method: check the gains, the model's parameters, the "
        "initial state and the reference (a pole of its path makes the law grow "
        "without bound); divergence_bound= stops such runs earlier",
        t=t,
        x=x,
    )


@shared(runaway=_RUNAWAY)
def nonfinite_error(
    name: str, what: str, t: float, x, cause: str = "", size: float = math.nan
) -> SimulationError:
    """The error of a run whose derivative, output or guard value is not finite.

    Parameters
    ----------
    name : str
        The loop's name.
    what : str
        What is not finite ("state derivative", "output y"...).
    t : float
        The time.
    x : array_like
        The loop state then.
    cause : str, default ""
        What made it non-finite, when known (the sentence replaces the
        generic advice).
    %(runaway)s

    Examples
    --------
    >>> err = nonfinite_error("loop", "state derivative", 1.0, [0.0])
    >>> str(err).split(";")[0]
    'loop: non-finite state derivative at t = 1 (x = [0.])'
    >>> type(nonfinite_error("loop", "state derivative", 1.0, [1e300], size=1.0))
    <class 'zdcontrol.exceptions.DivergenceError'>
    """
    factor = growth(x, size)
    if factor:
        return runaway_error(name, f"its {what} overflowed", t, x, factor)
    values = np.asarray(x, dtype=float).reshape(-1)
    if not cause and np.any(np.isnan(values)):
        cause = (
            "the state itself is NaN: a block's update function returned NaN "
            "earlier (check the initial state and the parameters for NaN)"
        )
    advice = cause or (
        "the loop left the region where its model is defined (a square root or "
        "logarithm of a negative number, a division by zero in the plant or the "
        "reference): check the initial state, the gains and the reference"
    )
    return SimulationError(
        f"{name}: non-finite {what} at t = {t:.6g} (x = {format_state(x)}); {advice}",
        t=t,
        x=x,
    )


@shared(runaway=_RUNAWAY)
def solver_error(
    name: str,
    reason: str,
    t: float,
    t_end: float,
    x,
    method: str,
    advice: str = "",
    size: float = math.nan,
) -> SimulationError:
    """The error of a run the integrator could not continue.

    Parameters
    ----------
    name : str
        The loop's name.
    reason : str
        What the integrator reported.
    t, t_end : float
        Where it stopped, and the last sample time.
    x : array_like
        The state there.
    method : str
        The integration method in use (the advice never suggests it).
    advice : str, default ""
        A sentence replacing the generic advice.
    %(runaway)s

    Examples
    --------
    The advice never names the method in use:

    >>> err = solver_error("loop", "step size underflow", 0.5, 1.0, [2.0], "LSODA")
    >>> "try method='Radau'" in str(err), "try method='LSODA'" in str(err)
    (True, False)

    A state far beyond the run's size is a divergence:

    >>> err = solver_error("loop", "step limit", 3.6, 10.0, [2e4], "LSODA", size=1.0)
    >>> type(err).__name__, "method=" in str(err)
    ('DivergenceError', False)
    """
    factor = growth(x, size)
    if factor:
        return runaway_error(name, f"the solver stopped ({reason})", t, x, factor)
    if not advice:
        others = [m for m in ("LSODA", "Radau") if m != method]
        suggestion = " or ".join(f"method={m!r}" for m in others)
        advice = (
            f"the loop may be stiff (try {suggestion}, or looser rtol/atol) or "
            "leave its valid region (check the gains and the initial state)"
        )
    return SimulationError(
        f"{name}: {reason} (method={method!r}; the solver stopped at t = {t:.6g} of "
        f"{t_end:.6g} with x = {format_state(x)}); {advice}",
        t=t,
        x=x,
    )


#: The advice of a guard that does not know its model's Case.
GENERAL_ADVICE = (
    "Start away from where it vanishes, loosen the guard (tol=, umax=), or use a "
    "law that does not divide by it (zgd_controller, regularized_zd_controller)."
)


def singularity_error(
    block: str,
    description: str,
    tol: float,
    max_ratio: float,
    t: float,
    x,
    value,
    *,
    advice: str = "",
    numerator: float = math.nan,
) -> SingularityError:
    """The error raised when a guard of a block trips (for every backend).

    A guard trips in one of two ways, and the message names which: its
    divisor fell below ``tol``, or the command ``numerator / divisor`` would
    exceed the limit ``umax`` (``max_ratio``) with the divisor above ``tol``.

    Parameters
    ----------
    block : str
        Name of the block.
    description, tol, max_ratio, advice
        Those of the :class:`~zdcontrol.Guard` that tripped (an empty
        ``advice`` gives :data:`GENERAL_ADVICE`).
    t : float
        Time.
    x : array_like
        Plant state seen by the block.
    value : float
        The divisor's value.
    numerator : float, optional
        What the law divides by it (for the command's size in the message).

    Returns
    -------
    SingularityError

    Examples
    --------
    >>> err = singularity_error("zd", "det A", 1e-6, 1e6, 0.5, [0.0, 1.0], 1e-9)
    >>> str(err).split(";")[0]
    'zd: det A = 1.000e-09 fell below the tolerance 1e-06 at t = 0.5 (x = [0. 1.])'
    >>> err = singularity_error(
    ...     "zd", "det A", 1e-6, 1e3, 0.5, [0.0], 0.01, numerator=50.0
    ... )
    >>> str(err).split(" (x")[0]
    'zd: the command |u| = 5.000e+03 exceeds the limit umax = 1000 at t = 0.5'
    """
    state = np.array2string(np.asarray(x, dtype=float), precision=6)
    if not abs(value) >= tol:
        head = (
            f"{block}: {description} = {value:.3e} fell below the tolerance {tol:g} "
            f"at t = {t:.6g} (x = {state}); the control law divides by it."
        )
    else:
        command = abs(numerator / value) if math.isfinite(numerator) else math.nan
        size = f"|u| = {command:.3e} " if math.isfinite(command) else ""
        head = (
            f"{block}: the command {size}exceeds the limit umax = {max_ratio:g} at "
            f"t = {t:.6g} (x = {state}); the law divides by {description} = "
            f"{value:.3e}, above its tolerance {tol:g}."
        )
    return SingularityError(
        f"{head} {advice or GENERAL_ADVICE}",
        t=t,
        x=x,
        tol=tol,
        value=value,
    )


def guard_holds(value: float, numerator: float, tol: float, max_ratio: float) -> bool:
    """Whether a guard's divisor is safe: ``|value| >= tol`` and the ratio bounded.

    The one statement of a guard's condition; the generated code prints the
    same comparison.

    Parameters
    ----------
    value, numerator : float
        The divisor and what is divided by it.
    tol, max_ratio : float
        The guard's tolerance and largest admissible ``|numerator / value|``.

    Returns
    -------
    bool
        False also for a NaN value.

    Examples
    --------
    >>> inf = float("inf")
    >>> guard_holds(0.5, 1.0, 1e-6, inf), guard_holds(1e-9, 1.0, 1e-6, inf)
    (True, False)
    >>> guard_holds(1e-3, 10.0, 1e-6, 1e3)
    False
    """
    return abs(value) >= tol and abs(numerator) <= max_ratio * abs(value)
