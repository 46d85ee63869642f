"""Many runs of one loop in one call: ``run_adams``, ``run_dopri``.

The batch engine's entry points, bound into a loop's module with the
integrators (:mod:`zdcontrol.sim.kernels.interface`): every run of a chunk
integrated one after the other (the numba versions release the GIL, so
chunks run in parallel on threads). :func:`run_chunk` is written once and
bound once per integrator, under the name of its entry point, with
``kernel_run`` that integrator's one-run function (``adams_run``,
``dopri_run``), so that numba compiles only the one in use and caches each
under its own name.
"""

from __future__ import annotations

from .common import kernel_run

__all__ = ["ENTRY_POINTS", "KERNEL_FUNCTIONS", "RUNNERS", "run_chunk"]


def keep(i, result, codes, t_stop, detail, steps):
    """Store run ``i``'s ``(code, t_stop, detail, steps)``."""
    codes[i] = result[0]
    t_stop[i] = result[1]
    detail[i] = result[2]
    steps[i] = result[3]


def run_chunk(
    ts, X0, P, T, U, rtol, atol, bound, max_steps, h0, hmin, hmax, store_x, nout,
    ng, sel, X, Y, codes, t_stop, detail, steps, fail_x,
):  # fmt: skip
    """Every run of a chunk with the integrator bound as ``kernel_run``.

    Run ``i`` starts from ``X0[i]`` with parameters ``P[i]`` and writes into
    ``X[i]``, ``Y[i]``, ``fail_x[i]`` and the ``i``-th item of ``codes``,
    ``t_stop``, ``detail``, ``steps``; the other arguments are those of
    :func:`zdcontrol.sim.kernels.dopri.dopri_run`.
    """
    for i in range(X0.shape[0]):
        result = kernel_run(
            ts, X0[i], P[i], T, U, rtol, atol, bound, max_steps, h0, hmin, hmax,
            store_x, nout, ng, sel, X[i], Y[i], fail_x[i],
        )  # fmt: skip
        keep(i, result, codes, t_stop, detail, steps)
    return 0


#: The entry point of each kernel method.
RUNNERS = {"adams": "run_adams", "dopri5": "run_dopri"}

#: Each entry point's one-run integrator (its ``kernel_run``).
ENTRY_POINTS = {"run_adams": "adams_run", "run_dopri": "dopri_run"}


#: The functions of this module that are bound into a loop's module
#: (:func:`run_chunk` once per entry point).
KERNEL_FUNCTIONS = (keep,)
