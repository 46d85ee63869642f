"""The python-control backend: the blocks' own update and output functions.

:class:`ControlBackend` integrates a loop with python-control's evaluation
of the interconnection (``_rhs`` and ``_out``, what
:func:`control.input_output_response` integrates, with its linear
interpolation of the inputs), stepped by the one scipy driver
(:mod:`zdcontrol.sim.driver`): the same steps and samples as
``input_output_response``, and what a run of zdcontrol adds (a stop keeps the
samples before it; the divergence bound is an event; a step limit).

Each run evaluates a private copy of the loop (:func:`private_copy`): the
blocks' parameters (python-control keeps them on the system while it
integrates) and a guarded block's pending singularity belong to the run,
so runs in several threads never share them.
"""

from __future__ import annotations

import copy
import math
import time
import warnings

import control as ct
import numpy as np

from ...base.outcome import (
    Code,
    RunOutcome,
    divergence_error,
    format_state,
    growth,
    nonfinite_error,
    run_size,
    solver_error,
)
from ...exceptions import SimulationError, SingularityError
from ..driver import Stop, integrate
from ..options import SolverOptions
from ..response import Runs
from ..signature import LoopSignature, signature_of
from .base import Backend, Chunk

__all__ = ["ControlBackend", "private_copy", "run_control"]


def private_copy(sys_: ct.InputOutputSystem) -> ct.InputOutputSystem:
    """A copy of a system whose per-run state is its own.

    The blocks are shallow copies (their expressions and compiled functions
    are shared, they never change during a run) with their own parameter
    dictionaries and, for a :class:`~zdcontrol.SymbolicIOSystem`, their own
    pending singularity (its ``__copy__`` binds its functions to the copy).

    Parameters
    ----------
    sys_ : control.InputOutputSystem

    Returns
    -------
    control.InputOutputSystem

    Examples
    --------
    A run's parameters are its own (equal, never the same dictionary):

    >>> import control as ct
    >>> lag = ct.nlsys(lambda t, x, u, p: -p["a"] * x + u, None, inputs="u",
    ...                states="x1", outputs="y", params={"a": 2.0})
    >>> loop = ct.interconnect([lag], inputs="u", outputs="y")
    >>> run = private_copy(loop)
    >>> run.syslist[0] is lag, run.syslist[0].params == lag.params
    (False, True)
    >>> run.syslist[0].params is lag.params
    False
    """
    clone = copy.copy(sys_)
    for attr in ("params", "_current_params"):
        if isinstance(getattr(sys_, attr, None), dict):
            setattr(clone, attr, dict(getattr(sys_, attr)))
    if isinstance(sys_, ct.InterconnectedSystem):
        clone.syslist = [private_copy(s) for s in sys_.syslist]
    return clone


def _blocks(sys_) -> list:
    found = []
    for sub in getattr(sys_, "syslist", [sys_]):
        if sub is not sys_ and hasattr(sub, "syslist"):
            found += _blocks(sub)
        else:
            found.append(sub)
    return found


def _pending(blocks) -> SingularityError | None:
    """The earliest pending singularity of the run's guarded blocks."""
    found = [b.singularity for b in blocks if getattr(b, "singularity", None)]
    return min(found, key=lambda e: e.t) if found else None


class _Malformed(Exception):
    """A block function returned something other than a real vector."""


def _real_vector(value, size: int, what: str) -> np.ndarray:
    """``value`` as ``size`` real numbers, or :class:`_Malformed` saying why not."""
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        kind = "complex" if array.dtype.kind == "c" else f"non-real ({array.dtype})"
        raise _Malformed(f"the {what} has {kind} values")
    if array.size != size:
        raise _Malformed(
            f"the {what} has {array.size} values where {size} are expected"
        )
    return array.astype(float).reshape(size)


def _evaluation_error(sig: LoopSignature, exc: Exception, t: float, x) -> Exception:
    """The run's error for an exception raised by evaluating the blocks."""
    if isinstance(exc, SingularityError):
        return exc
    if isinstance(exc, _Malformed):
        return SimulationError(
            f"{sig.name}: {exc} at t = {t:.6g} (x = {format_state(x)}); an update "
            "function must return one real number per state, an output function "
            "one per output: check the functions of the python-control blocks",
            t=t,
            x=x,
        )
    if isinstance(exc, SimulationError):
        return nonfinite_error(sig.name, "state derivative or output", t, x)
    error = SimulationError(
        f"{sig.name}: evaluating the loop's blocks raised {type(exc).__name__}: "
        f"{exc} at t = {t:.6g}; check the blocks' update and output functions",
        t=t,
        x=x,
    )
    error.__cause__ = exc
    return error


def run_control(
    loop: ct.InputOutputSystem,
    sig: LoopSignature,
    T: np.ndarray,
    x0: np.ndarray,
    U: np.ndarray,
    params: dict,
    options: SolverOptions,
):
    """One run of a loop through python-control's evaluation.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (a private copy is made).
    sig : LoopSignature
        Its names.
    T, x0, U : numpy.ndarray
        Checked sample times, initial state and inputs.
    params : dict
        Checked parameter overrides.
    options : SolverOptions
        A scipy method, tolerances, step options, bound and step limit.

    Returns
    -------
    X, Y : numpy.ndarray
        ``(n, N)``, ``(ny, N)``: the samples (NaN where not reached).
    outcome : RunOutcome
    steps : int
    """
    run = private_copy(loop)
    blocks = _blocks(run)
    n, N = x0.size, T.size
    bound = options.divergence_bound
    Y = np.full((len(sig.output_labels), N), np.nan)
    error: Exception | None = None
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        run._update_params(dict(params))

        def ufun(t):
            # python-control's interpolation of the inputs (input_output_response)
            idx = np.clip(np.searchsorted(T, t, side="left"), 1, len(T) - 1)
            dt = (t - T[idx - 1]) / (T[idx] - T[idx - 1])
            return U[..., idx - 1] * (1.0 - dt) + U[..., idx] * dt

        def fun(t, x):
            try:
                return _real_vector(run._rhs(t, x, ufun(t)), n, "state derivative")
            except Exception as exc:
                at = getattr(exc, "t", None)
                raise Stop(
                    Code.SINGULAR
                    if isinstance(exc, SingularityError)
                    else Code.NONFINITE,
                    t if at is None else at,
                    x,
                    error=_evaluation_error(sig, exc, t, x),
                ) from exc

        try:
            outputs = run._out(T[0], x0, U[:, 0] if U.shape[0] else np.zeros(0))
            _real_vector(outputs, len(sig.output_labels), "output")
        except Exception as exc:
            error = _evaluation_error(sig, exc, float(T[0]), x0)
        if error is None:
            res = integrate(
                fun,
                None,
                T,
                x0,
                options.method,
                options.rtol,
                options.atol,
                dict(options.solver_kwargs),
                bound if n else math.inf,
                options.max_steps,
            )
            X, reached, steps = res.X, res.reached, res.steps
            error = _driver_error(sig, res, T, options, run_size(X[:, :reached]))
        else:
            X, reached, steps = np.full((n, N), np.nan), 1, 0
            X[:, 0] = x0
        error = _earliest(error, _pending(blocks))
        for block in blocks:
            if getattr(block, "singularity", None) is not None:
                block.singularity = None
        error = _samples(run, sig, T, X, Y, U, reached, bound, error, blocks)
    if error is None:
        return X, Y, RunOutcome("ok", float(T[-1])), steps
    return X, Y, RunOutcome.from_error(error), steps


def _driver_error(sig, res, T, options, size) -> Exception | None:
    if res.error is not None:
        if res.code == Code.NONFINITE and growth(res.x_stop, size):
            # a block's evaluation overflowed on a state that grew without bound
            what = "state derivative or output"
            return nonfinite_error(sig.name, what, res.t_stop, res.x_stop, size=size)
        return res.error
    if res.code == Code.OK:
        return None
    if res.code == Code.DIVERGED:
        label = sig.state_labels[res.detail]
        return divergence_error(
            sig.name,
            label,
            float(res.x_stop[res.detail]),
            res.t_stop,
            res.x_stop,
            options.divergence_bound,
        )
    if res.code == Code.NONFINITE:
        return nonfinite_error(sig.name, "state", res.t_stop, res.x_stop, size=size)
    reason = res.message or f"the step limit ({options.max_steps} steps) was reached"
    return solver_error(
        sig.name,
        reason,
        res.t_stop,
        float(T[-1]),
        res.x_stop,
        options.method,
        size=size,
    )


def _samples(run, sig, T, X, Y, U, reached, bound, error, blocks):
    """The outputs at the samples before the stop; an earlier failure there."""
    t_stop = math.inf if error is None or error.t is None else error.t
    for k in range(reached):
        if T[k] >= t_stop and k > 0:
            break
        u = U[:, k] if U.shape[0] else np.zeros(0)
        try:
            y = _real_vector(run._out(T[k], X[:, k], u), Y.shape[0], "output")
        except Exception as exc:
            return _earliest(error, _evaluation_error(sig, exc, float(T[k]), X[:, k]))
        Y[:, k] = y
        values = np.concatenate([np.abs(X[:, k]), np.abs(y)])
        if not np.all(np.isfinite(values)):
            what = nonfinite_error(sig.name, "state or output", float(T[k]), X[:, k])
            return _earliest(error, what)
        if math.isfinite(bound) and np.any(values > bound):
            i = int(np.argmax(values))
            label = [*sig.state_labels, *sig.output_labels][i]
            over = divergence_error(
                sig.name, label, values[i], float(T[k]), X[:, k], bound
            )
            return _earliest(error, over)
    return _earliest(error, _pending(blocks))


def _earliest(a, b):
    if a is None or (b is not None and b.t is not None and b.t < a.t):
        return b
    return a


class ControlBackend(Backend):
    """Runs through python-control's evaluation of the loop's blocks.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop (blocks pickle, so the backend goes to worker processes).
    """

    name = "control"

    def __init__(self, loop: ct.InputOutputSystem):
        self.loop = loop
        self.signature = signature_of(loop)
        self.output_labels = list(self.signature.output_labels)

    def run(self, chunk: Chunk) -> Runs:
        """Integrate the runs of a chunk, each on a private copy of the loop.

        As :meth:`.base.Backend.run`.
        """
        sig, T = self.signature, chunk.timepts
        sel = self.selected(chunk)
        n, N = sig.nstates, T.size
        X = np.empty((chunk.size, n, N if chunk.store_states else 0))
        Y = np.empty((chunk.size, sel.size, N))
        outcomes = []
        steps = np.zeros(chunk.size, dtype=np.int64)
        start = time.perf_counter()
        for i in range(chunk.size):
            Xi, Yi, outcome, steps[i] = run_control(
                self.loop,
                sig,
                T,
                chunk.initial_states[i],
                chunk.inputs,
                chunk.params[i],
                chunk.options,
            )
            if chunk.store_states:
                X[i] = Xi
            Y[i] = Yi[sel]
            outcomes.append(outcome)
        return Runs(
            T,
            X,
            Y,
            [sig.output_labels[j] for j in sel],
            outcomes,
            [chunk.options.method] * chunk.size,
            steps,
            chunk.inputs,
            self.name,
            time.perf_counter() - start,
        )
