"""The choice of a backend: the one place where ``backend=`` is decided.

:func:`choose` turns a plan's ``backend`` (``"auto"``, ``"python"``,
``"numba"``, ``"compiled"``, ``"control"``) into a prepared
:class:`~zdcontrol.sim.backends.base.Backend`: the fused backend with the
loop's cached :class:`~zdcontrol.CompiledLoop`
(:func:`zdcontrol.sim.cache.compiled_for` applies the ``"auto"`` rule), or
python-control's, for ``backend="control"`` and, with one
:class:`FallbackWarning` naming the block, for a loop the fused backends
cannot fuse.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import control as ct

from ...exceptions import ModelError
from ..cache import compiled_for
from ..options import KERNEL_METHODS
from ..plan import RunPlan
from .base import Backend
from .control import ControlBackend
from .fused import FusedBackend

__all__ = ["FallbackWarning", "choose", "warn_fallback"]


class FallbackWarning(UserWarning):
    """The compiled backend could not fuse a loop and python-control runs it.

    Examples
    --------
    An opaque :func:`control.nlsys` block (Python functions, no symbolic
    form) cannot be fused:

    >>> import warnings, numpy as np, control as ct, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> gain = ct.nlsys(None, lambda t, x, u, p: u, inputs="v", outputs="w",
    ...                 name="gain")
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("sin(t)", 4), actuator=gain)
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     resp = zd.simulate(loop, np.linspace(0, 0.5, 11))
    >>> [w.category.__name__ for w in caught]
    ['FallbackWarning']
    >>> resp.outputs.shape, resp.info.backend
    ((8, 11), 'control')
    """


def warn_fallback(loop, backend: str, reason: str | None, stacklevel: int = 2):
    """The one warning for a loop the compiled backends cannot fuse.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The loop.
    backend : str
        The backend asked for.
    reason : str
        Why it cannot be fused (names the block).
    stacklevel : int, default 2
        As :func:`warnings.warn`.
    """
    warnings.warn(
        f"backend={backend!r}: cannot compile {loop.name} ({reason}); simulating "
        "it with python-control (backend='control') instead",
        FallbackWarning,
        stacklevel=stacklevel + 1,
    )


def choose(
    plan: RunPlan, loop: ct.InputOutputSystem, stacklevel: int = 2
) -> tuple[Backend, RunPlan, float]:
    """The backend of a plan, and the plan it runs.

    Parameters
    ----------
    plan : RunPlan
        The checked plan.
    loop : control.InputOutputSystem
        Its loop.
    stacklevel : int, default 2
        Of the fallback warning (the caller's caller by default).

    Returns
    -------
    backend : Backend
    plan : RunPlan
        The plan, with ``method="auto"`` resolved to ``"LSODA"`` when the
        runs go through python-control (which cannot run the batch kernels).
    spent : float
        Seconds of compilation spent.

    Raises
    ------
    ModelError
        For a loop that cannot be fused and a kernel method (``"adams"``,
        ``"dopri5"``), which only the fused backends run.
    """
    spent = 0.0
    if plan.backend != "control":
        compiled, reason, spent = compiled_for(loop, plan.backend, runs=plan.nruns)
        if compiled is not None:
            return FusedBackend(compiled), plan, spent
        if plan.options.method in KERNEL_METHODS:
            raise ModelError(
                f"cannot compile {loop.name} ({reason}): method="
                f"{plan.options.method!r} runs in the fused backends only; use one "
                "of scipy's methods (e.g. method='LSODA')"
            )
        warn_fallback(loop, plan.backend, reason, stacklevel=stacklevel + 1)
    if plan.options.method == "auto":
        plan = replace(plan, options=replace(plan.options, method="LSODA"))
    return ControlBackend(loop), plan, spent
