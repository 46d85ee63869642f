"""Many runs of one loop in one call: :func:`run_adams`, :func:`run_dopri`.

The batch engine's entry points, bound into a loop's module with the
integrators (:mod:`zdcontrol.sim.kernels.interface`): every run of a chunk
integrated one after the other (the numba versions release the GIL, so
chunks run in parallel on threads). One entry point per integrator, so
that numba compiles only the one in use.
"""

from __future__ import annotations

from .adams import adams_run
from .dopri import dopri_run

__all__ = ["KERNEL_FUNCTIONS", "RUNNERS", "run_adams", "run_dopri"]


def keep(i, result, codes, t_stop, detail, steps):
    """Store run ``i``'s ``(code, t_stop, detail, steps)``."""
    codes[i] = result[0]
    t_stop[i] = result[1]
    detail[i] = result[2]
    steps[i] = result[3]


def run_adams(
    ts, X0, P, T, U, rtol, atol, bound, max_steps, h0, hmin, hmax, store_x, nout,
    ng, sel, X, Y, codes, t_stop, detail, steps, fail_x,
):  # fmt: skip
    """Every run of a chunk with the Adams kernel."""
    for i in range(X0.shape[0]):
        result = adams_run(
            ts, X0[i], P[i], T, U, rtol, atol, bound, max_steps, h0, hmin, hmax,
            store_x, nout, ng, sel, X[i], Y[i], fail_x[i],
        )  # fmt: skip
        keep(i, result, codes, t_stop, detail, steps)
    return 0


def run_dopri(
    ts, X0, P, T, U, rtol, atol, bound, max_steps, h0, hmin, hmax, store_x, nout,
    ng, sel, X, Y, codes, t_stop, detail, steps, fail_x,
):  # fmt: skip
    """Every run of a chunk with the Dormand–Prince kernel."""
    for i in range(X0.shape[0]):
        result = dopri_run(
            ts, X0[i], P[i], T, U, rtol, atol, bound, max_steps, h0, hmin, hmax,
            store_x, nout, ng, sel, X[i], Y[i], fail_x[i],
        )  # fmt: skip
        keep(i, result, codes, t_stop, detail, steps)
    return 0


#: The entry point of each kernel method.
RUNNERS = {"adams": "run_adams", "dopri5": "run_dopri"}


#: The functions of this module that are bound into a loop's module.
KERNEL_FUNCTIONS = (keep, run_adams, run_dopri)
