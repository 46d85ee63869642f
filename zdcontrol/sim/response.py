"""The runs' arrays and the one response builder every run path returns through.

Every backend returns its runs as a :class:`Runs` (arrays over the runs and
one :class:`~zdcontrol.RunOutcome` per run); :func:`responses` turns them
into python-control time responses, each truncated to the samples before
its stop (at least the first) and with ``resp.outcome`` and ``resp.info``
(a :class:`RunInfo`), and :func:`deliver` raises the first failed run's
error when asked to. This is the only place where a failed run is
truncated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import control as ct
import numpy as np

from ..base.outcome import RunOutcome
from ..base.validation import check_choice
from .failures import explain

__all__ = ["RunInfo", "Runs", "check_on_failure", "deliver", "response", "responses"]

OnFailure = Literal["raise", "return"]


@dataclass(frozen=True)
class RunInfo:
    """How a response was computed (``resp.info``).

    Parameters
    ----------
    backend : {"python", "numba", "control"}
        The backend that ran (after ``"auto"`` chose, or a fallback).
    compile_time : float
        Seconds of compilation spent by this call (0.0 when the compiled loop
        came from the cache, and for ``"control"``).
    integration_time : float
        Seconds spent integrating.
    method : str, default ""
        The integrator that produced the run (``"LSODA"``, ``"adams"``...).

    Examples
    --------
    >>> RunInfo("python", 0.0, 0.02).backend
    'python'
    """

    backend: str
    compile_time: float
    integration_time: float
    method: str = ""


def check_on_failure(on_failure) -> OnFailure:
    """Check ``on_failure`` ("raise" or "return").

    Parameters
    ----------
    on_failure : object
        The argument as given.

    Returns
    -------
    str

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For another value.
    """
    checked = check_choice(on_failure, "on_failure", ("raise", "return"))
    return "raise" if checked == "raise" else "return"


@dataclass
class Runs:
    """Many runs of one loop as arrays (what every backend returns).

    Attributes
    ----------
    timepts : numpy.ndarray
        The sample times ``(N,)``.
    states : numpy.ndarray
        ``(nruns, nstates, N)`` sampled states (``(nruns, nstates, 0)`` when
        they were not stored); NaN at and after a run's stop (the initial
        state is always kept).
    outputs : numpy.ndarray
        ``(nruns, len(output_labels), N)`` sampled outputs; NaN at and after
        a run's stop (at the first sample too when the run stops there).
    output_labels : list of str
        The stored outputs.
    outcomes : list of RunOutcome
        How each run ended.
    methods : list of str
        The integrator of each run.
    steps : numpy.ndarray
        Steps of the integrator in each run (0 where not counted).
    inputs : numpy.ndarray
        ``(ninputs, N)``.
    backend : str
        ``"python"``, ``"numba"`` or ``"control"``.
    integration_time : float
        Seconds spent integrating these runs.
    """

    timepts: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    output_labels: list
    outcomes: list
    methods: list
    steps: np.ndarray
    inputs: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 0)))
    backend: str = ""
    integration_time: float = 0.0

    def __post_init__(self):
        # the samples at and after a run's stop are not part of it; its
        # initial state always is, but the outputs of a run that stops at the
        # first sample are not defined, on any backend
        for i, outcome in enumerate(self.outcomes):
            if not outcome.ok:
                after = self.timepts >= outcome.t_stop
                self.outputs[i][:, after] = np.nan
                after[0] = False
                if self.states.shape[2]:
                    self.states[i][:, after] = np.nan

    @property
    def status(self) -> list:
        """Each run's status."""
        return [o.status for o in self.outcomes]

    @property
    def t_stop(self) -> np.ndarray:
        """Each run's stop time."""
        return np.array([o.t_stop for o in self.outcomes], dtype=float)

    @property
    def errors(self) -> list:
        """Each run's error (None for an ``"ok"`` run)."""
        return [o.error for o in self.outcomes]

    def outcome(self, i: int) -> RunOutcome:
        """Run ``i``'s outcome.

        Parameters
        ----------
        i : int

        Returns
        -------
        RunOutcome
        """
        return self.outcomes[i]

    @classmethod
    def concat(cls, parts: list) -> Runs:
        """Join chunks (in run order) into one :class:`Runs`.

        Parameters
        ----------
        parts : list of Runs
            Over the same sample times and stored signals.

        Returns
        -------
        Runs
        """
        first = parts[0]
        return cls(
            first.timepts,
            np.concatenate([p.states for p in parts]),
            np.concatenate([p.outputs for p in parts]),
            list(first.output_labels),
            [o for p in parts for o in p.outcomes],
            [m for p in parts for m in p.methods],
            np.concatenate([p.steps for p in parts]),
            first.inputs,
            first.backend,
            float(sum(p.integration_time for p in parts)),
        )


def kept(T: np.ndarray, outcome: RunOutcome) -> int:
    """How many samples of a run its response keeps: those before its stop.

    Parameters
    ----------
    T : numpy.ndarray
        The sample times.
    outcome : RunOutcome
        The run's end.

    Returns
    -------
    int
        All for an ``"ok"`` run, else the samples strictly before ``t_stop``
        (at least the first).

    Examples
    --------
    >>> kept(np.linspace(0, 1, 11), RunOutcome("diverged", 0.45))
    5
    """
    if outcome.ok:
        return T.size
    return max(1, int(np.sum(T < outcome.t_stop)))


def _inputs_at(T: np.ndarray, U: np.ndarray, t: float) -> np.ndarray:
    """The inputs at ``t``, interpolated linearly as python-control does."""
    if not U.size or not np.isfinite(t):
        return np.zeros(U.shape[0] if U.ndim else 0)
    return np.array([np.interp(t, T, row) for row in U])


def response(
    sig,
    T: np.ndarray,
    X: np.ndarray,
    Y: np.ndarray,
    U: np.ndarray,
    outcome: RunOutcome,
    info: RunInfo,
    params=None,
) -> ct.TimeResponseData:
    """One run's python-control response, truncated to its samples before the stop.

    Parameters
    ----------
    sig : LoopSignature
        The loop's names.
    T, X, Y, U : numpy.ndarray
        Sample times, states ``(n, N)``, outputs ``(ny, N)``, inputs.
    outcome : RunOutcome
        How the run ended (``resp.outcome``; a failure with its cause, a pole
        of a reference or the block that made a value non-finite, named by
        :func:`~zdcontrol.sim.failures.explain`).
    info : RunInfo
        How it was computed (``resp.info``).
    params : mapping, optional
        The parameter overrides used (stored on the response).

    Returns
    -------
    control.TimeResponseData
    """
    if not outcome.ok and T.size:
        outcome = explain(
            sig, outcome, float(T[0]), params, _inputs_at(T, U, outcome.t_stop)
        )
    n = kept(T, outcome)
    resp = ct.TimeResponseData(
        T[:n],
        Y[:, :n],
        X[:, :n] if sig.nstates else None,
        U[:, :n],
        params=dict(params or {}),
        issiso=sig.issiso,
        output_labels=list(sig.output_labels),
        input_labels=list(sig.input_labels),
        state_labels=list(sig.state_labels) or None,
        sysname=sig.name,
        title="Input/output response for " + sig.name,
        transpose=False,
        return_x=False,
        squeeze=None,
        success=outcome.ok,
        message=None if outcome.ok else outcome.message,
    )
    if not resp.ninputs:
        resp.plot_inputs = False  # so that resp.plot() works without inputs
    resp.outcome = outcome
    resp.info = info
    return resp


def responses(sig, runs: Runs, params, compile_time: float = 0.0) -> list:
    """Every run of ``runs`` as a response (see :func:`response`).

    Parameters
    ----------
    sig : LoopSignature
        The loop's names.
    runs : Runs
        With the states and every output stored.
    params : sequence of mapping
        Each run's parameter overrides.
    compile_time : float, default 0.0
        The compilation this call spent (on the first response).

    Returns
    -------
    list of control.TimeResponseData
    """
    share = runs.integration_time / max(1, len(runs.outcomes))
    out = []
    for i, outcome in enumerate(runs.outcomes):
        info = RunInfo(
            runs.backend, compile_time if i == 0 else 0.0, share, runs.methods[i]
        )
        out.append(
            response(
                sig,
                runs.timepts,
                runs.states[i],
                runs.outputs[i],
                runs.inputs,
                outcome,
                info,
                params[i],
            )
        )
    return out


def deliver(items: list, on_failure: str) -> list:
    """Raise the first failed run's error (``"raise"``), or return the runs.

    Parameters
    ----------
    items : list
        Responses (or anything with an ``outcome``), in run order.
    on_failure : {"raise", "return"}

    Returns
    -------
    list
        ``items``.

    Raises
    ------
    SingularityError, DivergenceError, SimulationError
        With ``on_failure="raise"``, the first failed run's.
    """
    if on_failure == "raise":
        for item in items:
            if not item.outcome.ok and item.outcome.error is not None:
                raise item.outcome.error
    return items
