"""The outcome of a fused run from its status code (one description per code).

The fused backends (the scipy driver, ODEPACK's LSODA and the batch kernels)
end a run with a code of :class:`~zdcontrol.base.outcome.Code`, a time, a
state and a detail; :func:`describe` turns them into the
:class:`~zdcontrol.RunOutcome` and the library's error, with the wording of
:mod:`zdcontrol.base.outcome` and the loop's names.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..base.outcome import (
    Code,
    RunOutcome,
    divergence_error,
    nonfinite_error,
    singularity_error,
    solver_error,
)
from ..exceptions import DivergenceError, SimulationError, SingularityError
from ..symbolic.iosys import TIME
from ..symbolic.names import lambdify
from .culprit import culprit

__all__ = ["GuardInfo", "LoopMeta", "Stopped", "describe", "explain", "reference_pole"]

#: A reference signal this many times larger at the stop than a little
#: before it (or not finite there) has a pole there.
POLE_RATIO = 1e3


@dataclass(frozen=True)
class GuardInfo:
    """A guard of a fused loop, for its error message."""

    block: str
    description: str
    tol: float
    max_ratio: float
    nseen: int
    advice: str = ""


@dataclass(frozen=True)
class LoopMeta:
    """What error messages need of a fused loop: names and guards."""

    name: str
    state_labels: tuple
    output_labels: tuple
    guards: tuple


@dataclass(frozen=True)
class Stopped:
    """Where and why a fused run stopped (before it is described).

    ``final``: ODEPACK gave up (no continuation can do better).
    """

    code: int
    t: float
    x: np.ndarray
    detail: int = -1
    message: str = ""
    final: bool = False


def _seen(meta: LoopMeta, ns, gi, t, x, p, T, U):
    """The guard's value and numerator, and the plant state its block sees."""
    values = np.zeros(2 * len(meta.guards))
    seen = np.zeros(sum(g.nseen for g in meta.guards))
    with np.errstate(all="ignore"):
        try:
            ns["guards"](t, x, p, T, U, values)
            ns["seen"](t, x, p, T, U, seen)
        except (ArithmeticError, ValueError):
            values[:] = np.nan
    start = sum(g.nseen for g in meta.guards[:gi])
    value, numerator = float(values[2 * gi]), float(values[2 * gi + 1])
    return value, numerator, seen[start : start + meta.guards[gi].nseen]


def _output(ns, j, t, x, p, T, U, ny) -> float:
    y = np.full(ny, np.nan)
    with np.errstate(all="ignore"):
        try:
            ns["outputs"](t, x, p, T, U, y)
        except (ArithmeticError, ValueError):
            pass
    return float(y[j])


def describe(
    meta: LoopMeta,
    ns: dict,
    stop: Stopped,
    p: np.ndarray,
    T: np.ndarray,
    U: np.ndarray,
    bound: float,
    method: str,
    max_steps: int,
    size: float,
) -> RunOutcome:
    """The outcome of a fused run that stopped.

    Parameters
    ----------
    meta : LoopMeta
        The loop's names and guards.
    ns : dict
        Its loaded module (for the guard values and the state a guard's
        block sees).
    stop : Stopped
        The code, time, state and detail.
    p, T, U : numpy.ndarray
        The run's parameter vector, sample times and inputs.
    bound : float
        The divergence bound.
    method : str
        The integrator in use.
    max_steps : int
        The step limit.
    size : float
        The run's size at its start (:func:`~zdcontrol.base.outcome.run_size`): a
        solver failure with the state far beyond it is a divergence.

    Returns
    -------
    RunOutcome
    """
    code, t, x, detail = stop.code, stop.t, stop.x, stop.detail
    n = len(meta.state_labels)
    error: Exception
    if code == Code.OK:
        return RunOutcome("ok", t)
    if code == Code.SINGULAR:
        g = meta.guards[detail]
        value, numerator, seen = _seen(meta, ns, detail, t, x, p, T, U)
        error = singularity_error(
            g.block,
            g.description,
            g.tol,
            g.max_ratio,
            t,
            seen,
            value,
            advice=g.advice,
            numerator=numerator,
        )
    elif code == Code.DIVERGED:
        if detail < n:
            label, value = meta.state_labels[detail], float(x[detail])
        else:
            j = detail - n
            label = meta.output_labels[j]
            value = _output(ns, j, t, x, p, T, U, len(meta.output_labels))
        error = divergence_error(meta.name, label, value, t, x, bound)
    elif code == Code.NONFINITE:
        what = "state derivative or output"
        if 0 <= detail < n and not np.isfinite(x[detail]):
            what = f"state {meta.state_labels[detail]}"
        error = nonfinite_error(meta.name, what, t, x, size=size)
    else:
        reason, advice = _solver_failure(code, detail, stop.message, method, max_steps)
        error = solver_error(
            meta.name, reason, t, float(T[-1]), x, method, advice=advice, size=size
        )
    return RunOutcome.from_error(error)


@functools.lru_cache(maxsize=64)
def _path_function(outputs: tuple):
    return lambdify([TIME], list(outputs), "numpy")


def _signals(outputs: tuple, t: float) -> np.ndarray:
    with np.errstate(all="ignore"):
        try:
            values = _path_function(outputs)(t)
        except (ArithmeticError, ValueError, TypeError):
            return np.full(len(outputs), np.nan)
        return np.asarray(values, dtype=float).reshape(-1)


def reference_pole(references: tuple, t: float, t0: float = 0.0) -> str | None:
    """Why the run stopped at ``t``, when a reference path has a pole there.

    A signal ``yd[k]`` of a reference that is not finite at ``t``, or
    :data:`POLE_RATIO` times larger there than a hundredth of the run
    earlier, while finite there: the path (or one of its derivatives) goes
    to infinity at ``t``, and so does any law that follows it.

    Parameters
    ----------
    references : tuple
        :attr:`~zdcontrol.sim.signature.LoopSignature.references`.
    t : float
        Where the run stopped.
    t0 : float, default 0.0
        Where it started.

    Returns
    -------
    str or None
        The sentence naming the reference, the signal and the fix; None when
        no reference blows up at ``t``.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> from zdcontrol.sim.signature import signature_of
    >>> sig = signature_of(zd.reference("tan(t)", 1))
    >>> reference_pole(sig.references, 1.5707) [:40]
    'the reference ref: its path tan(t) has a'
    >>> reference_pole(sig.references, 1.0) is None
    True
    """
    if not np.isfinite(t):
        return None
    before = t - 0.01 * max(t - t0, 1e-3)
    for name, path, outputs, labels in references:
        now, earlier = _signals(outputs, t), _signals(outputs, before)
        for k, (a, b) in enumerate(zip(now, earlier, strict=True)):
            if not np.isfinite(b):
                continue
            if not np.isfinite(a) or abs(a) > POLE_RATIO * (1.0 + abs(b)):
                shown = f"{abs(a):.3g}" if np.isfinite(a) else "not finite"
                return (
                    f"the reference {name}: its path {path} has a pole at t = "
                    f"{t:.6g} (|{labels[k]}| is {shown} there, {abs(b):.3g} at "
                    f"t = {before:.6g}), and any law that follows it grows "
                    "without bound; end timepts before the pole, or choose a "
                    "path that is finite on the horizon"
                )
    return None


def explain(
    sig, outcome: RunOutcome, t0: float = 0.0, params=None, u=None
) -> RunOutcome:
    """A failed run's outcome, with its cause: a pole of a reference, or a block.

    A run that blows up because its reference does (``tan(t)`` through
    ``t = pi/2``) stops as a divergence, a solver failure or a guard's
    singularity, whose messages point at the gains or the divisor; the
    outcome then becomes a divergence that names the reference and the pole.
    A run that stops as a solver failure where a block's function is not
    finite (a square root of a negative state) names the block, the signal
    and its expression (:func:`~zdcontrol.sim.culprit.culprit`).

    Parameters
    ----------
    sig : LoopSignature
        The loop's names and references.
    outcome : RunOutcome
        How the run ended.
    t0 : float, default 0.0
        The start of the run.
    params : dict, optional
        The run's parameter overrides.
    u : array_like, optional
        The loop's inputs at the stop.

    Returns
    -------
    RunOutcome
        ``outcome`` itself when it is ``"ok"`` or no cause is found.
    """
    error = outcome.error
    if outcome.ok or not isinstance(error, SimulationError | SingularityError):
        return outcome
    x = getattr(error, "x", None)
    cause = reference_pole(sig.references, outcome.t_stop, t0)
    if cause is None:
        return _block_cause(sig, outcome, x, params, u)
    stopped = str(error).split("; ")[0]  # what happened, not its advice
    return RunOutcome.from_error(
        DivergenceError(
            f"{sig.name}: {cause}. The run stopped there: {stopped}",
            t=outcome.t_stop,
            x=x,
        )
    )


def _block_cause(sig, outcome: RunOutcome, x, params, u) -> RunOutcome:
    """A solver failure where a block is not finite, described by that block."""
    if outcome.status != "solver failure" or sig.wiring is None or x is None:
        return outcome
    values = dict(sig.param_values) | dict(params or {})
    u = np.zeros(len(sig.input_labels)) if u is None else u
    found = culprit(sig.wiring, values, outcome.t_stop, x, u)
    if found is None:
        return outcome
    what, cause = found
    return RunOutcome.from_error(
        nonfinite_error(sig.name, what, outcome.t_stop, x, cause=cause)
    )


def _solver_failure(code, detail, message, method, max_steps) -> tuple[str, str]:
    """The reason and the advice of a solver failure."""
    if code == Code.STEP_CAP:
        stiff = (
            ""
            if method in ("LSODA", "Radau", "BDF")
            else ", or the loop is stiff (method='LSODA')"
        )
        return (
            f"the step limit ({max_steps} steps) was reached",
            "the horizon is long for the loop's time scale (shorten timepts, or "
            "raise max_steps)" + stiff,
        )
    if code == Code.STIFF:
        return (
            f"{method} gave up: the loop is stiff here",
            "use method='auto' (LSODA for the stiff runs) or 'LSODA'",
        )
    reason = message or (
        "the solver needed a step below min_step"
        if detail == 1
        else "the step size fell below the round-off level of the time"
    )
    return reason, ""
