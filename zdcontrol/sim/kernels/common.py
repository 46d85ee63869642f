"""What the batch integrators share: codes, norms, the first step, samples, the bound.

The integrators of the batch engine (:mod:`zdcontrol.sim.kernels.adams`,
:mod:`zdcontrol.sim.kernels.dopri`) and the callbacks of ODEPACK's LSODA
(:func:`ode_rhs`, :func:`ode_jac`) are plain Python functions written for
numba (scalar loops, arrays allocated once per run, status codes instead of
exceptions). They call the loop's generated functions through the names of
the kernel interface (``call_rhs``, ``call_jac``, ``call_outputs``,
``call_guards``, declared below), which
:func:`zdcontrol.sim.kernels.interface.bind` resolves per loop: it binds the
functions of these modules into the loop's generated module, where numba
compiles them with the loop's functions as direct calls (and caches them next
to it), or where they run as plain Python with the same arithmetic.

Every function here returns a code of :class:`zdcontrol.base.outcome.Code`
(as the integers below), the stop time and a detail (a guard index, or the
index of the state, ``< nstates``, or output, ``nstates + j``, that left the
bound).

Sampling and the divergence bound are handled here for both integrators:
after each accepted step, :func:`advance` checks the state against the
bound, locates a crossing on the step's interpolant by bisection (to the
round-off of the time, as scipy's events), and writes the samples before it
(outputs, guards and the bound on the outputs are checked at each sample by
:func:`sample`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ...base.outcome import Code

__all__ = [
    "DOPRI",
    "KERNEL_FUNCTIONS",
    "NORDSIECK",
    "advance",
    "halt",
    "initial_step",
    "ode_jac",
    "ode_rhs",
    "rhs_halt",
    "sample",
    "sample_all",
    "wrms",
]


def _unbound(*args):
    raise RuntimeError(
        "the kernels call a loop's generated functions: bind them to a loop with "
        "zdcontrol.sim.kernels.interface.bind (or bind_python)"
    )


# The kernel interface: the loop's generated functions (see
# zdcontrol.sim.codegen), resolved per loop by interface.bind.
call_rhs: Callable = _unbound
call_jac: Callable = _unbound
call_outputs: Callable = _unbound
call_guards: Callable = _unbound
# The one-run integrator of an entry point (zdcontrol.sim.kernels.runs),
# resolved per entry point by interface.bind.
kernel_run: Callable = _unbound

OK = int(Code.OK)
DIVERGED = int(Code.DIVERGED)
SINGULAR = int(Code.SINGULAR)
NONFINITE = int(Code.NONFINITE)
STEP_FAILURE = int(Code.STEP_FAILURE)
STEP_CAP = int(Code.STEP_CAP)
STIFF = int(Code.STIFF)

#: The interpolant kinds of :func:`dense`.
DOPRI = 0
NORDSIECK = 1

#: Layout of the status array of the LSODA callbacks: code, time, bound,
#: detail, then the state where the run stopped.
ST_CODE, ST_T, ST_BOUND, ST_DETAIL, ST_X = 0, 1, 2, 3, 4


def exceeds(v, bound):
    """Index of the first entry of ``v`` with ``|v_i| > bound`` (or NaN), or -1."""
    for i in range(v.shape[0]):
        if not abs(v[i]) <= bound:
            return i
    return -1


def bound_code(v, i):
    """DIVERGED for a finite entry beyond the bound, NONFINITE for NaN/inf."""
    if math.isfinite(v[i]):
        return DIVERGED
    return NONFINITE


def rhs_code(code):
    """The run code and detail of a generated function's return value."""
    if code > 0:
        return SINGULAR, code - 1
    if code < 0:
        return NONFINITE, -1
    return OK, -1


def halt(code, t, detail, steps, x, fail_x):
    """A run that stops in the integrator itself: its result, state in ``fail_x``."""
    for i in range(x.shape[0]):
        fail_x[i] = x[i]
    return code, t, detail, steps


def rhs_halt(code, t, steps, x, fail_x):
    """A run stopped at ``(t, x)`` by a generated function's return ``code``."""
    run_code, detail = rhs_code(code)
    return halt(run_code, t, detail, steps, x, fail_x)


def wrms(v, w):
    """The weighted root-mean-square norm ``sqrt(mean((v / w)^2))``."""
    s = 0.0
    for i in range(v.shape[0]):
        q = v[i] / w[i]
        s += q * q
    return math.sqrt(s / v.shape[0])


def initial_step(order, t, x, f0, span, rtol, atol, xs, f1, p, T, U):
    """Hairer's HINIT: a first step for a method of local error order ``order``.

    Returns ``(code, h)``; ``code`` is the generated right-hand side's
    (evaluated once at ``t + h0``, the state in ``xs``).
    """
    n = x.shape[0]
    dnf = 0.0
    dny = 0.0
    for i in range(n):
        sk = atol + rtol * abs(x[i])
        q = f0[i] / sk
        dnf += q * q
        q = x[i] / sk
        dny += q * q
    h = 1e-6 if dnf <= 1e-10 or dny <= 1e-10 else 0.01 * math.sqrt(dny / dnf)
    h = min(h, span)
    for i in range(n):
        xs[i] = x[i] + h * f0[i]
    code = call_rhs(t + h, xs, p, T, U, f1)
    if code != 0:
        return code, h
    der2 = 0.0
    for i in range(n):
        sk = atol + rtol * abs(x[i])
        q = (f1[i] - f0[i]) / sk
        der2 += q * q
    der12 = max(math.sqrt(der2) / h, math.sqrt(dnf))
    h1 = max(1e-6, h * 1e-3) if der12 <= 1e-15 else math.pow(0.01 / der12, 1.0 / order)
    return 0, min(100.0 * h, h1, span)


def dense(kind, coef, nq, ref, h, t, out):
    """The step's interpolant at ``t``.

    ``DOPRI``: the continuous extension of order 4 of Dormand–Prince
    (Hairer's ``CONTD5``), ``coef`` its ``(5, n)`` coefficients, ``ref`` the
    step's start. ``NORDSIECK``: the Adams polynomial (LSODE's ``INTDY``),
    ``coef`` the Nordsieck array of order ``nq``, ``ref`` the step's end and
    ``h`` its size.
    """
    n = out.shape[0]
    if kind == DOPRI:
        th = (t - ref) / h
        th1 = 1.0 - th
        for i in range(n):
            out[i] = coef[0, i] + th * (
                coef[1, i] + th1 * (coef[2, i] + th * (coef[3, i] + th1 * coef[4, i]))
            )
        return
    s = (t - ref) / h
    for i in range(n):
        v = coef[nq, i]
        for j in range(nq - 1, -1, -1):
            v = coef[j, i] + s * v
        out[i] = v


def crossing(kind, coef, nq, ref, h, lo, hi, bound, xs):
    """The first time in ``(lo, hi]`` where the interpolant leaves the bound.

    Bisection on ``bound - max |x(t)|`` (positive at ``lo``, negative or NaN
    at ``hi``) down to the round-off of the time; returns the end of the
    last bracket (where the bound is exceeded), its state in ``xs``.
    """
    for _ in range(200):
        if hi - lo <= 4.0 * 2.220446049250313e-16 * max(abs(lo), abs(hi)):
            break
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        dense(kind, coef, nq, ref, h, mid, xs)
        if exceeds(xs, bound) >= 0:
            hi = mid
        else:
            lo = mid
    dense(kind, coef, nq, ref, h, hi, xs)
    return hi


def sample(t, x, p, T, U, bound, y, g):
    """Outputs and guards at one sample: ``(code, detail)``.

    A guard that trips is SINGULAR (its index), a guard value, a state or an
    output that is not finite is NONFINITE, an output beyond the bound is
    DIVERGED (``nstates + j``); outputs not evaluated are NaN.
    """
    for i in range(y.shape[0]):
        y[i] = np.nan
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return NONFINITE, i
    code = call_guards(t, x, p, T, U, g)
    if code != 0:
        return rhs_code(code)
    if call_outputs(t, x, p, T, U, y) != 0:
        return NONFINITE, -1
    j = exceeds(y, bound)
    if j >= 0:
        return DIVERGED, x.shape[0] + j
    return OK, -1


def sample_all(ts, X, p, T, U, bound, Y, g, stop):
    """Outputs of the sampled states ``X``; the first failing sample, if any.

    Writes ``Y`` for the samples before ``stop`` (an index); returns
    ``(k, code, detail)`` of the first sample that fails, or ``(stop, OK,
    -1)``.
    """
    x = np.empty(X.shape[0])
    y = np.empty(Y.shape[0])
    for k in range(stop):
        for i in range(X.shape[0]):
            x[i] = X[i, k]
        code, detail = sample(ts[k], x, p, T, U, bound, y, g)
        for i in range(Y.shape[0]):
            Y[i, k] = y[i]
        if code != OK:
            return k, code, detail
    return stop, OK, -1


def advance(
    kind, coef, nq, ref, h, t_old, t_new, x_new, ts, nxt, p, T, U, bound, store_x,
    sel, X, Y, y, g, xs, fail_x,
):  # fmt: skip
    """After an accepted step: the bound on the state, then the samples.

    Returns ``(code, t_stop, detail, nxt)``: OK with the next sample to
    write, or the failure (a crossing of the bound located on the
    interpolant; a failing sample at its time).
    """
    n = x_new.shape[0]
    until = t_new
    bad = exceeds(x_new, bound)
    if bad >= 0 and not math.isfinite(x_new[bad]):
        for i in range(n):
            fail_x[i] = x_new[i]
        return NONFINITE, t_new, bad, nxt
    if bad >= 0:
        until = crossing(kind, coef, nq, ref, h, t_old, t_new, bound, fail_x)
    while nxt < ts.shape[0] and (ts[nxt] <= t_new if bad < 0 else ts[nxt] < until):
        if ts[nxt] == t_new:
            for i in range(n):
                xs[i] = x_new[i]
        else:
            dense(kind, coef, nq, ref, h, ts[nxt], xs)
        code, detail = sample(ts[nxt], xs, p, T, U, bound, y, g)
        if code != OK:
            for i in range(n):
                fail_x[i] = xs[i]
            return code, ts[nxt], detail, nxt
        if store_x:
            for i in range(n):
                X[i, nxt] = xs[i]
        for i in range(sel.shape[0]):
            Y[i, nxt] = y[sel[i]]
        nxt += 1
    if bad >= 0:
        top = 0
        for i in range(n):
            if abs(fail_x[i]) > abs(fail_x[top]):
                top = i
        return DIVERGED, until, top, nxt
    return OK, t_new, -1, nxt


def start(
    order, ts, x0, p, T, U, rtol, atol, bound, h0, store_x, sel, X, Y, f0, f1, y,
    g, xs, fail_x,
):  # fmt: skip
    """A run's first sample and first step: ``(code, detail, h)``.

    NaN-fills ``X`` and ``Y``, samples ``ts[0]`` (``f0`` the derivative
    there) and chooses the first step: ``h0`` if > 0, else Hairer's HINIT
    for a method of local error order ``order`` (:func:`initial_step`, with
    ``xs`` and ``f1`` its work arrays). A failure leaves its state in
    ``fail_x``.
    """
    n = x0.shape[0]
    for j in range(ts.shape[0]):
        for i in range(sel.shape[0]):
            Y[i, j] = np.nan
        if store_x:
            for i in range(n):
                X[i, j] = np.nan
    for i in range(n):
        fail_x[i] = x0[i]
    bad = exceeds(x0, bound)
    if bad >= 0:
        return bound_code(x0, bad), bad, 0.0
    code, detail = rhs_code(call_rhs(ts[0], x0, p, T, U, f0))
    if code != OK:
        return code, detail, 0.0
    code, detail = sample(ts[0], x0, p, T, U, bound, y, g)
    if code != OK:
        return code, detail, 0.0
    if store_x:
        for i in range(n):
            X[i, 0] = x0[i]
    for i in range(sel.shape[0]):
        Y[i, 0] = y[sel[i]]
    span = ts[ts.shape[0] - 1] - ts[0]
    if h0 > 0.0:
        return OK, -1, min(h0, span)
    code, h = initial_step(order, ts[0], x0, f0, span, rtol, atol, xs, f1, p, T, U)
    if code != 0:
        for i in range(n):
            fail_x[i] = xs[i]
        code, detail = rhs_code(code)
        return code, detail, h
    return OK, -1, h


def ode_rhs(t, x, p, T, U, st):
    """LSODA's right-hand side (:func:`scipy.integrate.odeint`, ``tfirst``).

    Records the first failure in the status array ``st`` (code, time,
    detail, state; a state beyond ``st[ST_BOUND]`` counts) and returns NaN
    from then on, so that every later sample of the run is NaN and the
    samples before the failure are the run's.
    """
    n = x.shape[0]
    out = np.empty(n)
    if st[ST_CODE] != 0:
        for i in range(n):
            out[i] = np.nan
        return out
    code, detail = rhs_code(call_rhs(t, x, p, T, U, out))
    if code == OK:
        bad = exceeds(x, st[ST_BOUND])
        if bad >= 0:
            code, detail = bound_code(x, bad), bad
    if code != OK:
        st[ST_CODE] = code
        st[ST_T] = t
        st[ST_DETAIL] = detail
        for i in range(n):
            st[ST_X + i] = x[i]
            out[i] = np.nan
    return out


def ode_jac(t, x, p, T, U, st):
    """LSODA's Jacobian: analytic, by forward differences where it is not finite.

    At a point where the right-hand side is continuous but not
    differentiable (``sign(e) |e|^p`` at ``e = 0``, a finite-time activation)
    the analytic Jacobian divides by zero; the solver only needs an
    approximate Jacobian for its Newton iterations, so a difference quotient
    serves there.
    """
    n = x.shape[0]
    J = np.empty((n, n))
    if st[ST_CODE] != 0:
        for i in range(n):
            for j in range(n):
                J[i, j] = np.nan
        return J
    if call_jac(t, x, p, T, U, J) == 0:
        return J
    f0 = np.empty(n)
    f1 = np.empty(n)
    xs = np.empty(n)
    if call_rhs(t, x, p, T, U, f0) != 0:
        for i in range(n):
            for j in range(n):
                J[i, j] = 0.0
        return J
    for j in range(n):
        for i in range(n):
            xs[i] = x[i]
        h = 1.49e-8 * max(1.0, abs(x[j]))
        xs[j] += h
        code = call_rhs(t, xs, p, T, U, f1)
        for i in range(n):
            J[i, j] = (f1[i] - f0[i]) / h if code == 0 else 0.0
    return J


#: The functions of this module that are bound into a loop's module.
KERNEL_FUNCTIONS = (
    halt,
    rhs_halt,
    exceeds,
    bound_code,
    rhs_code,
    wrms,
    initial_step,
    dense,
    crossing,
    sample,
    sample_all,
    advance,
    start,
    ode_rhs,
    ode_jac,
)
