"""The Dormand–Prince 5(4) integrator of the batch engine, for one run.

:func:`dopri_run` integrates ``dx/dt = rhs(t, x)`` over the sample times
with the explicit embedded Runge–Kutta pair of Dormand and Prince (order 5,
error estimate of order 4, first-same-as-last), the PI step-size control and
the stiffness detection of Hairer's ``DOPRI5`` (Hairer, Nørsett & Wanner,
*Solving Ordinary Differential Equations I*, 2nd ed., II.4–II.5 and IV.2),
and samples the solution at the output times with the method's free
continuous extension of order 4 (Hairer's ``CONTD5``), so the steps are not
tied to the samples. The first step, the samples and the divergence bound
are those of :mod:`zdcontrol.sim.kernels.common`.

Like the other kernels it is a plain function that calls the loop through
the kernel interface (``call_rhs``...), bound per loop by
:func:`zdcontrol.sim.kernels.interface.bind`.

Examples
--------
``dx/dt = -x`` from 1, sampled at 0, 0.5 and 1, against ``exp(-t)``:

>>> import numpy as np
>>> from zdcontrol.sim.kernels.interface import bind_python
>>> def rhs(t, x, p, T, U, out):
...     out[0] = -x[0]
...     return 0
>>> def outputs(t, x, p, T, U, y):
...     y[0] = x[0]
...     return 0
>>> kernel = bind_python(rhs, outputs)
>>> ts = np.array([0.0, 0.5, 1.0])
>>> X, Y, fail = np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1)
>>> code, t_stop, detail, steps = kernel["dopri_run"](
...     ts, np.array([1.0]), np.zeros(0), ts, np.zeros((0, 3)), 1e-10, 1e-12,
...     np.inf, 10_000, 0.0, 0.0, np.inf, True, 1, 0, np.array([0]), X, Y, fail)
>>> int(code), float(t_stop)
(0, 1.0)
>>> bool(np.allclose(Y[0], np.exp(-ts), rtol=1e-9))
True
"""

from __future__ import annotations

import math

import numpy as np

from .common import (
    DOPRI,
    OK,
    STEP_CAP,
    STEP_FAILURE,
    STIFF,
    advance,
    call_rhs,
    halt,
    rhs_halt,
    start,
)

__all__ = ["KERNEL_FUNCTIONS", "dopri_run"]


# Dormand–Prince 5(4) coefficients (Hairer's DOPRI5).
C2, C3, C4, C5 = 0.2, 0.3, 0.8, 8.0 / 9.0
A21 = 0.2
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52 = 19372.0 / 6561.0, -25360.0 / 2187.0
A53, A54 = 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0
A64, A65 = 49.0 / 176.0, -5103.0 / 18656.0
A71, A73, A74 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0
A75, A76 = -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0
E5, E6, E7 = -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
D1, D3 = -12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0
D4, D5 = -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0
D6, D7 = -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0

# The tableau's rows of stages 3 to 7 (the last one the new point), each
# weighing the stages before it (``K[j]``, j from 0; zeros pad the rows),
# and their nodes; the weights of the error estimate and of the dense
# output's last term.
STAGES = (
    (A31, A32, 0.0, 0.0, 0.0, 0.0),
    (A41, A42, A43, 0.0, 0.0, 0.0),
    (A51, A52, A53, A54, 0.0, 0.0),
    (A61, A62, A63, A64, A65, 0.0),
    (A71, 0.0, A73, A74, A75, A76),
)
NODES = (C3, C4, C5, 1.0, 1.0)
ERROR = (E1, 0.0, E3, E4, E5, E6, E7)
DENSE = (D1, 0.0, D3, D4, D5, D6, D7)

# Step-size control (Hairer's defaults for DOPRI5).
SAFE, FAC1, FAC2, BETA = 0.9, 0.2, 10.0, 0.04
EXPO1 = 0.2 - BETA * 0.75
EPS = 2.220446049250313e-16
NSTIFF = 1000


def weighted(row, K, i, count):
    """``sum_{j < count} row[j] K[j, i]``, added from the first stage on."""
    acc = row[0] * K[0, i]
    for j in range(1, count):
        acc += row[j] * K[j, i]
    return acc


def dopri_run(
    ts, x0, p, T, U, rtol, atol, bound, max_steps, h0, hmin, hmax, store_x, nout,
    ng, sel, X, Y, fail_x,
):  # fmt: skip
    """Integrate one run with Dormand–Prince 5(4) and sample it at ``ts``.

    Parameters
    ----------
    ts : numpy.ndarray
        Increasing sample times; the run starts at ``ts[0]``.
    x0, p : numpy.ndarray
        Initial state and parameter vector.
    T, U : numpy.ndarray
        Times and values of the loop inputs (passed on to the loop).
    rtol, atol : float
        Tolerances of the local error estimate (per component, against
        ``atol + rtol * max(|x_old|, |x_new|)``).
    bound : float
        Divergence bound on the states (at every step, its crossing located
        on the interpolant) and on the outputs (at the samples); ``inf`` for
        none.
    max_steps : int
        Steps (accepted and rejected) after which the run stops as
        ``STEP_CAP``.
    h0, hmin, hmax : float
        The first step (0: chosen by Hairer's HINIT), the smallest step (the
        run stops as ``STEP_FAILURE``, detail 1, when it needs a smaller one;
        0: none) and the largest (``inf``: none).
    store_x : bool
        Whether to write the sampled states into ``X``.
    nout, ng : int
        Numbers of outputs and of guard values of the loop.
    sel : numpy.ndarray of int
        Which outputs to write into ``Y`` (rows of ``Y``, in that order).
    X, Y : numpy.ndarray
        ``(nstates, len(ts))`` (when ``store_x``) and ``(len(sel),
        len(ts))`` arrays filled with the samples; samples after a failure
        are NaN.
    fail_x : numpy.ndarray
        ``(nstates,)``: the state at which the run stopped.

    Returns
    -------
    code : int
        A :class:`zdcontrol.base.outcome.Code`.
    t_stop : float
        The last sample time for OK, else the time of the failure.
    detail : int
        The guard index (SINGULAR), or the index of the state (``<
        nstates``) or output (``nstates + j``) that left the bound; -1
        otherwise.
    steps : int
        Steps taken (accepted and rejected).
    """
    n = x0.shape[0]
    N = ts.shape[0]
    K = np.empty((7, n))
    x = x0.copy()
    xs = np.empty(n)
    x1 = np.empty(n)
    xsti = np.empty(n)
    r = np.empty((5, n))
    y = np.empty(nout)
    g = np.empty(ng)
    t = ts[0]
    t_end = ts[N - 1]
    code, detail, h = start(
        5, ts, x0, p, T, U, rtol, atol, bound, h0, store_x, sel, X, Y, K[0], K[1], y,
        g, xs, fail_x,
    )  # fmt: skip
    if code != OK:
        return code, t, detail, 0

    nxt = 1
    steps = 0
    accepted = 0
    facold = 1e-4
    rejected = False
    iasti = 0
    nonsti = 0
    while nxt < N:
        if steps >= max_steps:
            return halt(STEP_CAP, t, -1, steps, x, fail_x)
        if 0.1 * h <= abs(t) * EPS:
            return halt(STEP_FAILURE, t, 0, steps, x, fail_x)
        h = min(h, hmax)
        last = t + 1.01 * h >= t_end
        if last:
            h = t_end - t
        elif h < hmin:
            return halt(STEP_FAILURE, t, 1, steps, x, fail_x)
        steps += 1
        # stages 2..6, then the new point and its derivative (FSAL), each
        # argument in ``xs``
        for i in range(n):
            xs[i] = x[i] + h * A21 * K[0, i]
        tc = t + C2 * h
        code = call_rhs(tc, xs, p, T, U, K[1])
        s = 2
        while code == 0 and s < 7:
            row = STAGES[s - 2]
            for i in range(n):
                xs[i] = x[i] + h * weighted(row, K, i, s)
            tc = t + NODES[s - 2] * h
            if s == 5:  # stage 6's argument, for the stiffness test
                for i in range(n):
                    xsti[i] = xs[i]
            code = call_rhs(tc, xs, p, T, U, K[s])
            s += 1
        if code != 0:  # the stage that failed left its argument in ``xs``
            return rhs_halt(code, tc, steps, xs, fail_x)
        for i in range(n):  # the new point: stage 7's argument
            x1[i] = xs[i]

        err = 0.0
        for i in range(n):
            sk = atol + rtol * max(abs(x[i]), abs(x1[i]))
            q = h * weighted(ERROR, K, i, 7) / sk
            err += q * q
        err = math.sqrt(err / n)
        if not math.isfinite(err):
            return halt(STEP_FAILURE, t, 0, steps, x, fail_x)
        fac11 = math.pow(err, EXPO1)
        if err > 1.0:
            h = h / min(1.0 / FAC1, fac11 / SAFE)
            rejected = True
            continue

        accepted += 1
        if accepted % NSTIFF == 0 or iasti > 0:
            stnum = 0.0
            stden = 0.0
            for i in range(n):
                q = K[6, i] - K[5, i]
                stnum += q * q
                q = x1[i] - xsti[i]
                stden += q * q
            if stden > 0.0 and h * math.sqrt(stnum / stden) > 3.25:
                nonsti = 0
                iasti += 1
                if iasti == 15:
                    return halt(STIFF, t, -1, steps, x, fail_x)
            else:
                nonsti += 1
                if nonsti == 6:
                    iasti = 0

        t_new = t_end if last else t + h
        for i in range(n):
            dx = x1[i] - x[i]
            bspl = h * K[0, i] - dx
            r[0, i] = x[i]
            r[1, i] = dx
            r[2, i] = bspl
            r[3, i] = dx - h * K[6, i] - bspl
            r[4, i] = h * weighted(DENSE, K, i, 7)
        code, t_stop, detail, nxt = advance(
            DOPRI, r, 0, t, h, t, t_new, x1, ts, nxt, p, T, U, bound, store_x, sel,
            X, Y, y, g, xs, fail_x,
        )  # fmt: skip
        if code != OK:
            return code, t_stop, detail, steps
        for i in range(n):
            x[i] = x1[i]
            K[0, i] = K[6, i]
        t = t_new

        fac = fac11 / math.pow(facold, BETA)
        fac = max(1.0 / FAC2, min(1.0 / FAC1, fac / SAFE))
        h_new = h / fac
        if rejected:
            h_new = min(h_new, h)
        facold = max(err, 1e-4)
        rejected = False
        h = h_new
    return OK, t_end, -1, steps


#: The functions of this module that are bound into a loop's module.
KERNEL_FUNCTIONS = (weighted, dopri_run)
