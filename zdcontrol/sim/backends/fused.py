"""The fused backends (``"python"``, ``"numba"``): a loop's generated module.

:class:`FusedBackend` runs a chunk with the loop's
:class:`~zdcontrol.CompiledLoop`: the scipy methods one run at a time
(:func:`zdcontrol.sim.fused_run.run_scipy`), the batch kernels (``"adams"``,
``"dopri5"``, ``"auto"``) for the whole chunk in one call
(:func:`zdcontrol.sim.fused_run.run_kernels`). It is picklable (the
compiled loop carries its generated source), so workers receive it once.
"""

from __future__ import annotations

import time

import numpy as np

from ..compiled import CompiledLoop
from ..fused_run import run_kernels, run_scipy
from ..options import KERNEL_METHODS
from ..response import Runs
from .base import Backend, Chunk

__all__ = ["FusedBackend"]


class FusedBackend(Backend):
    """Runs through a loop's :class:`~zdcontrol.CompiledLoop`.

    Parameters
    ----------
    compiled : CompiledLoop
        The fused loop.
    """

    def __init__(self, compiled: CompiledLoop):
        self.compiled = compiled
        self.name = compiled.backend
        self.output_labels = compiled.output_labels

    def run(self, chunk: Chunk) -> Runs:
        """Integrate a chunk's runs with the fused loop: see :meth:`.Backend.run`."""
        c = self.compiled
        T, U, options = chunk.timepts, chunk.inputs, chunk.options
        sel = self.selected(chunk)
        P = np.array(
            [c.param_vector(c.known_params(p)) for p in chunk.params], dtype=float
        ).reshape(chunk.size, len(c.param_names))
        fn = c.functions()
        if options.method in KERNEL_METHODS or options.method == "auto":
            c.kernels_ready(options.method)
            start = time.perf_counter()
            X, Y, outcomes, methods, steps = run_kernels(
                fn, c.meta, options.method, T, chunk.initial_states, P, U, options,
                sel, chunk.store_states,
            )  # fmt: skip
        else:
            start = time.perf_counter()
            n, N = c.nstates, T.size
            X = np.empty((chunk.size, n, N if chunk.store_states else 0))
            Y = np.empty((chunk.size, sel.size, N))
            outcomes, methods = [], []
            steps = np.zeros(chunk.size, dtype=np.int64)
            for i in range(chunk.size):
                single = run_scipy(
                    fn, c.meta, T, chunk.initial_states[i], P[i], U, options
                )
                if chunk.store_states:
                    X[i] = single.X
                Y[i] = single.Y[sel]
                outcomes.append(single.outcome)
                methods.append(single.method)
                steps[i] = single.steps
        return Runs(
            T,
            X,
            Y,
            [c.output_labels[j] for j in sel],
            outcomes,
            methods,
            steps,
            U,
            self.name,
            time.perf_counter() - start,
        )
