"""Variable-order Adams integrator of the batch engine, for one run.

:func:`adams_run` integrates ``dx/dt = rhs(t, x)`` with the Adams–Moulton
methods of orders 1 to 12 in Nordsieck form, corrected by functional
iteration, with the step-size and order selection of Hindmarsh's LSODE
(``STODE``/``CFODE``; A. C. Hindmarsh, "ODEPACK, a systematized collection of
ODE solvers", 1983) — the non-stiff half of LSODA. It samples at the output
times by evaluating the Nordsieck polynomial (LSODE's ``INTDY``) and never
steps past the last sample. On a smooth non-stiff loop at tight tolerances it
needs several times fewer right-hand-side evaluations than an explicit
Runge–Kutta pair; on a stiff one its corrector keeps failing to converge, and
the run ends as ``STIFF`` so that ``method="auto"`` hands it to LSODA. The
first step, the samples and the divergence bound are those of
:mod:`zdcontrol.sim.kernels.common`.

The arguments and returns are those of
:func:`zdcontrol.sim.kernels.dopri.dopri_run`.

Examples
--------
The oscillator ``x'' = -x`` from ``x = 1`` (two states) against ``cos t``
over one period, the smooth kind of problem where a high Adams order takes
long steps:

>>> import numpy as np
>>> from zdcontrol.sim.kernels.interface import bind_python
>>> def oscillator(t, x, p, T, U, out):
...     out[0], out[1] = x[1], -x[0]
...     return 0
>>> def position(t, x, p, T, U, y):
...     y[0] = x[0]
...     return 0
>>> run = bind_python(oscillator, position)["adams_run"]
>>> ts = np.linspace(0.0, 2 * np.pi, 9)
>>> X, Y = np.zeros((2, 9)), np.zeros((1, 9))
>>> code, t_stop, detail, steps = run(
...     ts, np.array([1.0, 0.0]), np.zeros(0), ts, np.zeros((0, 9)), 1e-10,
...     1e-12, np.inf, 10_000, 0.0, 0.0, np.inf, True, 1, 0, np.array([0]), X, Y,
...     np.zeros(2))
>>> int(code), bool(np.allclose(Y[0], np.cos(ts), atol=1e-7))
(0, True)
>>> bool(np.allclose(X[1], -np.sin(ts), atol=1e-7))
True
"""

from __future__ import annotations

import math

import numpy as np

from .common import (
    NORDSIECK,
    OK,
    STEP_CAP,
    STEP_FAILURE,
    STIFF,
    advance,
    call_rhs,
    halt,
    rhs_halt,
    start,
    wrms,
)

__all__ = ["KERNEL_FUNCTIONS", "MAXORD", "adams_run"]


#: Highest Adams order.
MAXORD = 12

# Corrector convergence failures within STIFF_WINDOW steps after which a run
# counts as stiff (a non-stiff run has a few now and then).
STIFF_NCF = 25
STIFF_WINDOW = 100


def adams_coefficients():
    """LSODE's CFODE for the Adams methods: ``el[nq, :nq+1]`` and ``tesco[nq]``."""
    el = np.zeros((MAXORD + 1, MAXORD + 2))
    tesco = np.zeros((MAXORD + 2, 3))
    pc = np.zeros(MAXORD + 2)
    el[1, 0] = 1.0
    el[1, 1] = 1.0
    tesco[1, 0] = 0.0
    tesco[1, 1] = 2.0
    tesco[2, 0] = 1.0
    tesco[MAXORD, 2] = 0.0
    pc[1] = 1.0
    rqfac = 1.0
    for nq in range(2, MAXORD + 1):
        rq1fac = rqfac
        rqfac = rqfac / nq
        fnqm1 = float(nq - 1)
        # coefficients of p(x) (x + nq - 1), p(x) = prod_{i<nq-1} (x + i)
        pc[nq] = 0.0
        for i in range(nq, 1, -1):
            pc[i] = pc[i - 1] + fnqm1 * pc[i]
        pc[1] = fnqm1 * pc[1]
        # integrals over [-1, 0] of p(x) and x p(x)
        pint = pc[1]
        xpin = pc[1] / 2.0
        tsign = 1.0
        for i in range(2, nq + 1):
            tsign = -tsign
            pint += tsign * pc[i] / i
            xpin += tsign * pc[i] / (i + 1)
        el[nq, 0] = pint * rq1fac
        el[nq, 1] = 1.0
        for i in range(2, nq + 1):
            el[nq, i] = rq1fac * pc[i] / i
        agamq = rqfac * xpin
        ragq = 1.0 / agamq
        tesco[nq, 1] = ragq
        if nq < MAXORD:
            tesco[nq + 1, 0] = ragq * rqfac / (nq + 1)
        tesco[nq - 1, 2] = ragq
    return el, tesco


def nordsieck_rescale(yh, nq, rh):
    """Scale the Nordsieck array to the step ``rh * h``."""
    r = 1.0
    for j in range(1, nq + 1):
        r *= rh
        for i in range(yh.shape[1]):
            yh[j, i] *= r


def nordsieck_predict(yh, nq, sign):
    """Multiply by the Pascal matrix (``sign`` 1) or undo it (``sign`` -1)."""
    n = yh.shape[1]
    for k in range(1, nq + 1):
        for j in range(nq - k, nq):
            for i in range(n):
                yh[j, i] += sign * yh[j + 1, i]


def step_ratio(norm, exponent, scale):
    """LSODE's ``1 / (scale * norm^(1/exponent) + scale * 1e-6)``."""
    return 1.0 / (scale * math.pow(norm, 1.0 / exponent) + scale * 1e-6)


def adams_run(
    ts, x0, p, T, U, rtol, atol, bound, max_steps, h0, hmin, hmax, store_x, nout,
    ng, sel, X, Y, fail_x,
):  # fmt: skip
    """Integrate one run with variable-order Adams and sample it at ``ts``.

    Parameters and returns as :func:`zdcontrol.sim.kernels.dopri.dopri_run`
    (``steps`` counts the steps tried).
    """
    el_all, tesco = adams_coefficients()
    n = x0.shape[0]
    N = ts.shape[0]
    yh = np.zeros((MAXORD + 1, n))
    acor = np.zeros(n)
    acnew = np.zeros(n)
    savf = np.empty(n)
    ewt = np.empty(n)
    xs = np.empty(n)
    y = np.empty(nout)
    g = np.empty(ng)
    t = ts[0]
    t_end = ts[N - 1]
    code, detail, h = start(
        2, ts, x0, p, T, U, rtol, atol, bound, h0, store_x, sel, X, Y, savf, acnew,
        y, g, xs, fail_x,
    )  # fmt: skip
    if code != OK:
        return code, t, detail, 0
    for i in range(n):
        yh[0, i] = x0[i]
        yh[1, i] = h * savf[i]
        ewt[i] = rtol * abs(x0[i]) + atol

    nq = 1
    ialth = 2
    rmax = 1e4
    crate = 0.7
    nfail = 0
    ncf = 0
    ncf_window = 0
    window = 0
    steps = 0
    nxt = 1
    while nxt < N:
        if steps >= max_steps:
            return halt(STEP_CAP, t, -1, steps, yh[0], fail_x)
        if h <= abs(t) * 4.4e-16 * 4.0:
            return halt(STEP_FAILURE, t, 0, steps, yh[0], fail_x)
        if h > hmax:
            nordsieck_rescale(yh, nq, hmax / h)
            h = hmax
        last = t + h * (1.0 + 1e-12) >= t_end
        if last:
            nordsieck_rescale(yh, nq, (t_end - t) / h)
            h = t_end - t
        elif h < hmin:
            return halt(STEP_FAILURE, t, 1, steps, yh[0], fail_x)
        steps += 1
        l = nq + 1  # noqa: E741 - LSODE's name
        t_new = t_end if last else t + h
        nordsieck_predict(yh, nq, 1.0)
        # functional iteration on the corrector
        for i in range(n):
            acor[i] = 0.0
            xs[i] = yh[0, i]
        m = 0
        delp = 0.0
        converged = False
        while True:
            code = call_rhs(t_new, xs, p, T, U, savf)
            if code != 0:
                return rhs_halt(code, t_new, steps, xs, fail_x)
            for i in range(n):
                acnew[i] = h * savf[i] - yh[1, i]
                savf[i] = acnew[i] - acor[i]
            dl = wrms(savf, ewt)
            for i in range(n):
                acor[i] = acnew[i]
                xs[i] = yh[0, i] + el_all[nq, 0] * acor[i]
            if m > 0:
                crate = max(0.2 * crate, dl / delp)
            dcon = dl * min(1.0, 1.5 * crate) / (tesco[nq, 1] * 0.5 / (nq + 2))
            if dcon <= 1.0:
                converged = True
                break
            m += 1
            if m == 3 or (m >= 2 and dl > 2.0 * delp):
                break
            delp = dl
        if not converged:
            nordsieck_predict(yh, nq, -1.0)
            ncf += 1
            if steps - window > STIFF_WINDOW:
                window, ncf_window = steps, 0
            ncf_window += 1
            if ncf_window == STIFF_NCF:
                # the corrector keeps diverging: h |lambda| ~ 1 on every step
                # tried, the step is bounded by stability, a stiff stretch
                return halt(STIFF, t, -1, steps, yh[0], fail_x)
            if ncf == 10:
                return halt(STEP_FAILURE, t, 0, steps, yh[0], fail_x)
            rmax = 2.0
            nordsieck_rescale(yh, nq, 0.25)
            h *= 0.25
            ialth = l
            continue
        ncf = 0
        dsm = wrms(acor, ewt) / tesco[nq, 1]
        if not math.isfinite(dsm):
            return halt(STEP_FAILURE, t_new, 0, steps, yh[0], fail_x)
        if dsm > 1.0:
            # error test failed: retract, and retry smaller (lower order later)
            nordsieck_predict(yh, nq, -1.0)
            nfail += 1
            rmax = 2.0
            if nfail >= 10:
                return halt(STEP_FAILURE, t, 0, steps, yh[0], fail_x)
            if nfail >= 3:
                rh = 0.1
                if nq > 1:
                    nq = 1
                code = call_rhs(t, yh[0], p, T, U, savf)
                if code != 0:
                    return rhs_halt(code, t, steps, yh[0], fail_x)
                h *= rh
                for i in range(n):
                    yh[1, i] = h * savf[i]
                ialth = 5
                continue
            rh = step_ratio(dsm, l, 1.2)
            if nq > 1:
                rhdn = step_ratio(wrms(yh[nq], ewt) / tesco[nq, 0], nq, 1.3)
                if rhdn > rh:
                    rh = rhdn
                    nq -= 1
            rh = min(rh, 0.9) if nfail == 1 else min(rh, 0.2)
            rh = max(rh, 1e-3)
            nordsieck_rescale(yh, nq, rh)
            h *= rh
            ialth = nq + 1
            continue

        # accepted
        nfail = 0
        for j in range(l):
            for i in range(n):
                yh[j, i] += el_all[nq, j] * acor[i]
        code, t_stop, detail, nxt = advance(
            NORDSIECK, yh, nq, t_new, h, t, t_new, yh[0], ts, nxt, p, T, U, bound,
            store_x, sel, X, Y, y, g, xs, fail_x,
        )  # fmt: skip
        if code != OK:
            return code, t_stop, detail, steps
        t = t_new
        for i in range(n):
            ewt[i] = rtol * abs(yh[0, i]) + atol

        ialth -= 1
        if ialth == 0:
            # choose the order (nq - 1, nq, nq + 1) with the largest step
            rhup = 0.0
            if l <= MAXORD:
                for i in range(n):
                    savf[i] = acor[i] - yh[MAXORD, i]
                rhup = step_ratio(wrms(savf, ewt) / tesco[nq, 2], l + 1, 1.4)
            rhsm = step_ratio(dsm, l, 1.2)
            rhdn = 0.0
            if nq > 1:
                rhdn = step_ratio(wrms(yh[nq], ewt) / tesco[nq, 0], nq, 1.3)
            newq = nq
            rh = rhsm
            if rhsm < rhup and rhup > rhdn:
                newq = nq + 1
                rh = rhup
            elif rhdn > rhsm and rhdn >= rhup:
                newq = nq - 1
                rh = rhdn
            if rh < 1.1:
                ialth = 3
            else:
                rh = min(rh, rmax)
                if newq == nq + 1:
                    r = el_all[nq, l - 1] / l
                    for i in range(n):
                        yh[l, i] = acor[i] * r
                nq = newq
                nordsieck_rescale(yh, nq, rh)
                h *= rh
                rmax = 10.0
                ialth = nq + 1
        elif ialth == 1 and l <= MAXORD:
            for i in range(n):
                yh[MAXORD, i] = acor[i]
    return OK, t_end, -1, steps


#: The functions of this module that are bound into a loop's module.
KERNEL_FUNCTIONS = (
    adams_coefficients,
    nordsieck_rescale,
    nordsieck_predict,
    step_ratio,
    adams_run,
)
