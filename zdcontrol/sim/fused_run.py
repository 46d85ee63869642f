"""Integrating a fused loop: LSODA through ODEPACK, the scipy driver, the batch kernels.

A fused loop is its generated module (:func:`zdcontrol.sim.loader.load`):
the loop's functions in one dialect and the integrators bound to them. Its
runs are integrated here, and end with a code that
:func:`zdcontrol.sim.failures.describe` turns into the run's outcome:

- ``method="LSODA"``: ODEPACK's LSODA through :func:`scipy.integrate.odeint`
  (output times ``T``, the analytic Jacobian; the same LSODA as
  ``solve_ivp(method="LSODA")`` without its per-step Python loop). ODEPACK
  has no events and cannot be stopped: the callbacks record the first stop
  (a guard, a non-finite value, a state beyond the bound) and return NaN
  from then on, so the samples before it are the run's; the run then
  continues from its last sample before the stop through the scipy driver
  (scipy's LSODA, the same tolerances), which locates the bound's crossing
  or meets the stop again and gives the samples up to it — one run, nothing
  integrated twice;
- the other scipy methods: the scipy driver (:mod:`zdcontrol.sim.driver`);
- ``"adams"``, ``"dopri5"``: the batch kernels, many runs in one call;
  ``"auto"``: Adams, and LSODA (as above) for the runs it finds stiff or
  that reach its step limit.

At every sample the outputs and the guards are evaluated and checked (a
guard that trips is singular, a non-finite value a solver failure, an
output beyond the bound a divergence).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import odeint

from ..base.outcome import Code, RunOutcome, run_size
from .driver import Stop, integrate
from .failures import LoopMeta, Stopped, describe
from .kernels.common import ST_BOUND, ST_CODE, ST_DETAIL, ST_T, ST_X
from .kernels.runs import RUNNERS
from .options import SolverOptions

__all__ = ["Single", "run_kernels", "run_scipy", "step_limits"]


#: Keywords of ``solve_ivp`` and their ``odeint`` equivalent for LSODA.
_ODEINT_KEYWORDS = {"max_step": "hmax", "min_step": "hmin", "first_step": "h0"}


@dataclass
class Single:
    """One run's samples and end: ``X`` ``(n, N)``, ``Y`` ``(ny, N)`` (NaN beyond)."""

    X: np.ndarray
    Y: np.ndarray
    outcome: RunOutcome
    method: str
    steps: int


def step_limits(options: SolverOptions) -> tuple[float, float, float]:
    """``(first_step, min_step, max_step)`` for the kernels (0, 0, inf: none)."""
    kw = options.solver_kwargs
    return (
        float(kw.get("first_step", 0.0)),
        float(kw.get("min_step", 0.0)),
        float(kw.get("max_step", math.inf)),
    )


def _status(n: int, bound: float) -> np.ndarray:
    st = np.zeros(ST_X + n)
    st[ST_BOUND] = bound
    return st


def _driver_functions(ns, T, p, U, n):
    """The loop's right-hand side and Jacobian as the scipy driver's callbacks."""
    call_rhs, rhs_code, ode_jac = ns["call_rhs"], ns["rhs_code"], ns["ode_jac"]
    st = _status(n, math.inf)

    def fun(t, x):
        out = np.empty(n)
        code = call_rhs(t, x, p, T, U, out)
        if code != 0:
            c, d = rhs_code(code)
            raise Stop(c, t, x, d)
        return out

    def jac(t, x):
        return ode_jac(t, x, p, T, U, st)

    return fun, jac


def _odeint(ns, T, x0, p, U, options: SolverOptions):
    """ODEPACK's LSODA within the run's step limit.

    ``mxstep`` bounds the steps of one sample interval, ``max_steps`` those
    of the whole run: when the steps counted from the start pass the limit in
    an interval, ODEPACK runs again from that interval's sample with what is
    left of the limit as its ``mxstep``, so it stops in that interval at the
    step where the limit is reached (or meets the run's stop before it),
    as the scipy driver and the batch kernels stop.

    Returns
    -------
    X : numpy.ndarray
        ``(n, N)`` samples, NaN after the valid ones.
    valid : int
        How many samples are valid.
    stop : Stopped or None
    spent : int
        The steps taken to reach the last valid sample.
    """
    X = np.full((x0.size, T.size), np.nan)
    X[:, 0] = x0
    start, spent = 0, 0
    while True:
        left = options.max_steps - spent
        if left == 0:
            cap = Stopped(int(Code.STEP_CAP), float(T[start]), X[:, start].copy())
            return X, start + 1, replace(cap, final=True), spent
        Xs, valid, stop, nst = _odeint_call(
            ns, T[start:], X[:, start], p, T, U, options, left
        )
        X[:, start : start + valid] = Xs[:, :valid]
        over = np.flatnonzero(nst[: min(valid, T.size - start - 1)] > left)
        if not over.size:
            done = int(nst[valid - 2]) if valid > 1 else 0
            return X, start + valid, stop, spent + done
        # the interval after sample start + j passed the limit (the first
        # interval cannot: ODEPACK stops it at left steps)
        j = int(over[0])
        spent += int(nst[j - 1])
        start += j


def _odeint_call(ns, times, x0, p, T, U, options: SolverOptions, mxstep: int):
    """One call of ODEPACK from ``times[0]``: the samples, how many are valid,
    the stop and ``nst`` (``T``, ``U``: the inputs' grid and values)."""
    n, N = x0.size, times.size
    st = _status(n, options.divergence_bound)
    extra = {_ODEINT_KEYWORDS[k]: v for k, v in options.solver_kwargs.items()}
    if math.isinf(extra.get("hmax", 0.0)):
        extra.pop("hmax")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        X, info = odeint(
            ns["ode_rhs"],
            x0,
            times,
            args=(p, T, U, st),
            Dfun=ns["ode_jac"],
            tfirst=True,
            rtol=options.rtol,
            atol=options.atol,
            full_output=True,
            mxstep=mxstep,
            tcrit=times[-1:],
            **extra,
        )
    X = np.ascontiguousarray(X.T)
    tcur, nst = np.asarray(info["tcur"], float), np.asarray(info["nst"], np.int64)
    stopped = st[ST_CODE] != 0
    # a sample is valid when ODEPACK reached its time (to the round-off of
    # the time: at tcrit it may stop a few ulps short), before any stop, and
    # it is finite
    slack = 1000.0 * np.finfo(float).eps * np.maximum(np.abs(times[1:]), 1.0)
    valid = 1
    while valid < N:
        reached = tcur[valid - 1] >= times[valid] - slack[valid - 1]
        before = not stopped or tcur[valid - 1] < st[ST_T]
        if not (reached and before and np.all(np.isfinite(X[:, valid]))):
            break
        valid += 1
    failed_row = X[:, valid].copy() if valid < N else None
    X[:, valid:] = np.nan
    if stopped:
        x = st[ST_X:].copy()
        stop = Stopped(int(st[ST_CODE]), st[ST_T], x, int(st[ST_DETAIL]))
        return X, valid, stop, nst
    if valid == N:
        return X, valid, None, nst
    # ODEPACK gave up in the interval after the last valid sample: at the step
    # limit (mxstep steps in that interval), or for another reason
    # (the row of that interval holds the state where it gave up)
    k = valid - 1
    done = int(nst[k]) - (int(nst[k - 1]) if k else 0)
    t, x = float(times[k]), X[:, k].copy()
    reached = float(tcur[k])
    if failed_row is not None and np.all(np.isfinite(failed_row)):
        if math.isfinite(reached) and times[k] <= reached <= times[-1]:
            t, x = reached, failed_row
    code = Code.STEP_CAP if done >= mxstep else Code.STEP_FAILURE
    message = "" if code == Code.STEP_CAP else f"LSODA: {info['message']}"
    return X, valid, Stopped(int(code), t, x, -1, message, final=True), nst


def _samples(ns, ng, T, X, Y, p, U, bound, start, stop):
    """Check and write the outputs of samples ``start..stop-1``: a stop or None."""
    if stop <= start:
        return None
    g = np.empty(ng)
    k, code, detail = ns["sample_all"](
        T[start:stop],
        X[:, start:stop],
        p,
        T,
        U,
        bound,
        Y[:, start:stop],
        g,
        stop - start,
    )
    if code == Code.OK:
        return None
    k += start
    return Stopped(int(code), float(T[k]), X[:, k].copy(), int(detail))


def run_scipy(
    ns: dict,
    meta: LoopMeta,
    T: np.ndarray,
    x0: np.ndarray,
    p: np.ndarray,
    U: np.ndarray,
    options: SolverOptions,
) -> Single:
    """One run with a scipy method (LSODA through ODEPACK, others the driver).

    Parameters
    ----------
    ns : dict
        The loop's loaded module.
    meta : LoopMeta
        Its names and guards.
    T, x0, p, U : numpy.ndarray
        Checked sample times, initial state, parameter vector and inputs.
    options : SolverOptions
        The method (one of scipy's), tolerances, step options, bound and step
        limit.

    Returns
    -------
    Single
        The samples (NaN where not reached) and the outcome.
    """
    n, N = x0.size, T.size
    ng = 2 * len(meta.guards)
    bound = options.divergence_bound
    Y = np.full((len(meta.output_labels), N), np.nan)
    steps = 0
    with np.errstate(all="ignore"):
        if options.method == "LSODA":
            X, valid, stop, steps = _odeint(ns, T, x0, p, U, options)
        else:
            X, valid, stop = np.full((n, N), np.nan), 1, None
            X[:, 0] = x0
        failed = _samples(ns, ng, T, X, Y, p, U, bound, 0, valid)
        driven = options.method != "LSODA" or (stop is not None and not stop.final)
        if failed is None and driven:
            # the driver runs the method, or continues LSODA after its stop
            first = valid - 1
            fun, jac = _driver_functions(ns, T, p, U, n)
            res = integrate(
                fun,
                jac,
                T[first:],
                X[:, first].copy(),
                options.method,
                options.rtol,
                options.atol,
                dict(options.solver_kwargs),
                bound,
                options.max_steps - steps,
            )
            steps += res.steps
            reached = first + res.reached
            X[:, first + 1 : reached] = res.X[:, 1 : res.reached]
            X[:, reached:] = np.nan
            stop = None
            if res.code != Code.OK:
                stop = Stopped(
                    res.code, res.t_stop, res.x_stop, res.detail, res.message
                )
            failed = _samples(ns, ng, T, X, Y, p, U, bound, first + 1, reached)
        if failed is not None:
            stop = failed
    if stop is None:
        return Single(X, Y, RunOutcome("ok", float(T[-1])), options.method, steps)
    outcome = describe(
        meta, ns, stop, p, T, U, bound, options.method, options.max_steps, run_size(X)
    )
    return Single(X, Y, outcome, options.method, steps)


def run_kernels(
    ns: dict,
    meta: LoopMeta,
    method: str,
    T: np.ndarray,
    X0: np.ndarray,
    P: np.ndarray,
    U: np.ndarray,
    options: SolverOptions,
    sel: np.ndarray,
    store_states: bool,
):
    """Many runs with the batch kernels (``"adams"``, ``"dopri5"``, ``"auto"``).

    Parameters
    ----------
    ns, meta
        As :func:`run_scipy`.
    method : {"adams", "dopri5", "auto"}
        The integrator; ``"auto"``: Adams, and LSODA for the runs it finds
        stiff or that reach the step limit.
    T : numpy.ndarray
        Sample times.
    X0, P : numpy.ndarray
        ``(nruns, n)`` initial states and ``(nruns, nparams)`` parameters.
    U : numpy.ndarray
        Inputs.
    options : SolverOptions
        Tolerances, bound and step limit (``method`` is ignored).
    sel : numpy.ndarray of int
        The outputs to keep.
    store_states : bool
        Keep the sampled states.

    Returns
    -------
    X, Y : numpy.ndarray
        ``(nruns, n, N or 0)`` and ``(nruns, len(sel), N)``, NaN after a stop.
    outcomes : list of RunOutcome
    methods : list of str
        The integrator of each run.
    steps : numpy.ndarray
    """
    nruns, n, N = X0.shape[0], X0.shape[1], T.size
    X = np.empty((nruns, n, N if store_states else 0))
    Y = np.empty((nruns, sel.size, N))
    codes = np.zeros(nruns, dtype=np.int64)
    t_stop = np.zeros(nruns)
    detail = np.full(nruns, -1, dtype=np.int64)
    steps = np.zeros(nruns, dtype=np.int64)
    fail_x = np.zeros((nruns, n))
    integrator = "adams" if method == "auto" else method
    bound = float(options.divergence_bound)
    with np.errstate(all="ignore"):
        ns[RUNNERS[integrator]](
            T, X0, P, T, U, float(options.rtol),
            float(options.atol), bound, int(options.max_steps), *step_limits(options),
            bool(store_states),
            len(meta.output_labels), 2 * len(meta.guards), sel, X, Y, codes, t_stop,
            detail, steps, fail_x,
        )  # fmt: skip
    outcomes: list = []
    methods = [integrator] * nruns
    lsoda = replace(options, method="LSODA")
    for i in range(nruns):
        code = int(codes[i])
        if method == "auto" and code in (Code.STIFF, Code.STEP_CAP):
            single = run_scipy(ns, meta, T, X0[i], P[i], U, lsoda)
            if store_states:
                X[i] = single.X
            Y[i] = single.Y[sel]
            outcomes.append(single.outcome)
            methods[i] = "LSODA"
            continue
        stop = Stopped(code, float(t_stop[i]), fail_x[i].copy(), int(detail[i]))
        if code in (Code.OK, Code.DIVERGED, Code.SINGULAR):
            size = math.nan
        elif store_states:
            size = run_size(X[i])
        else:
            # the size of a failed run needs its states: the run once more,
            # alone and stored (the same kernel gives the same numbers)
            one = run_kernels(
                ns, meta, integrator, T, X0[i : i + 1], P[i : i + 1], U, options,
                sel, True,
            )  # fmt: skip
            size = run_size(one[0][0])
        outcomes.append(
            describe(
                meta, ns, stop, P[i], T, U, bound, integrator, options.max_steps, size
            )
        )
    return X, Y, outcomes, methods, steps
