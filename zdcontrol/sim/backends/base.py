"""The backend interface: a loop prepared once, then chunks of runs.

A :class:`Backend` is prepared once per call (the python-control backend
holds the loop, the fused backend its :class:`~zdcontrol.CompiledLoop`);
it is picklable, so that an executor can send it to worker processes or a
dask cluster, and :meth:`Backend.run` integrates one :class:`Chunk` of the
plan's runs and returns them as a :class:`~zdcontrol.sim.response.Runs`
(arrays and one outcome per run). Nothing else about a run depends on the
backend.

A new backend (for instance one composing the numeric update and output
functions of a loop's blocks, Pinocchio calls included, into one
right-hand side) is one more subclass, and one more branch of
:func:`zdcontrol.sim.backends.choice.choose`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from ..options import SolverOptions
from ..response import Runs

__all__ = ["Backend", "Chunk"]


@dataclass(frozen=True)
class Chunk:
    """A slice of a plan's runs, as a worker receives it.

    Attributes
    ----------
    start : int
        The index of its first run in the plan.
    timepts, inputs : numpy.ndarray
        The plan's sample times and inputs.
    initial_states : numpy.ndarray
        ``(k, nstates)``.
    params : tuple of dict
        The runs' parameter overrides.
    options : SolverOptions
        Method, tolerances, step options, bound and step limit.
    outputs : numpy.ndarray or None
        The output rows to keep (None: all).
    store_states : bool
        Keep the sampled states.
    """

    start: int
    timepts: np.ndarray
    inputs: np.ndarray
    initial_states: np.ndarray
    params: tuple
    options: SolverOptions
    outputs: np.ndarray | None = None
    store_states: bool = True

    @property
    def size(self) -> int:
        """Number of runs."""
        return self.initial_states.shape[0]


class Backend(ABC):
    """A loop prepared for running chunks of runs (picklable).

    Attributes
    ----------
    name : str
        ``"control"``, ``"python"`` or ``"numba"`` (``resp.info.backend``).
    output_labels : list of str
        The loop's outputs.
    """

    name: str
    output_labels: list

    @abstractmethod
    def run(self, chunk: Chunk) -> Runs:
        """Integrate the runs of a chunk.

        Parameters
        ----------
        chunk : Chunk

        Returns
        -------
        Runs
            In the chunk's order; failures are outcomes, never raised.
        """

    def selected(self, chunk: Chunk) -> np.ndarray:
        """The output rows a chunk keeps.

        Parameters
        ----------
        chunk : Chunk

        Returns
        -------
        numpy.ndarray of int
        """
        if chunk.outputs is None:
            return np.arange(len(self.output_labels), dtype=np.int64)
        return np.asarray(chunk.outputs, dtype=np.int64)
