"""One fused numeric right-hand side (and Jacobian) of an affine plant.

The hybrid simulation integrates the plant between samples under a held
input; :func:`plant_functions` builds what it integrates, once per plant,
from the :class:`~zdcontrol.AffineSystem`'s ``f``, ``G`` and ``h`` with
sympy's common-subexpression elimination (``lambdify(cse=True)``).

numba is not used here on purpose: :func:`scipy.integrate.odeint` calls the
right-hand side through Python either way, and measured on the flexible
joint a numba-compiled right-hand side made one 1 ms hold interval slower
(149 us against 141 us, the JIT saving is lost in the call overhead) after
0.8 s of compilation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..base.docstrings import FIELDS, shared
from ..exceptions import ArgumentTypeError
from ..symbolic.names import lambdify
from .affine import AffineSystem
from .base import require_siso

__all__ = ["PlantFunctions", "plant_functions"]


@shared(fields=FIELDS)
@dataclass(frozen=True)
class PlantFunctions:
    """Numeric functions of a plant ``dx/dt = f(x) + G(x) u, y = h(x)``.

    %(fields)s
    rhs : callable
        ``rhs(x, t, u) -> dx/dt`` (the argument order of
        :func:`scipy.integrate.odeint`, with the held input ``u`` as its
        extra argument); ``x`` is a float array.
    jacobian : callable
        ``jacobian(x, t, u) -> d(dx/dt)/dx`` (n x n array).
    output : callable
        ``output(x) -> y``.
    state_names : list of str
        The states, in order.
    """

    rhs: Callable
    jacobian: Callable
    output: Callable
    state_names: list


def _compile(args, expr):
    return lambdify(args, expr, "math", cse=True)


def plant_functions(
    plant: AffineSystem, params: Mapping[str, float] | None = None
) -> PlantFunctions:
    """Fuse a plant's model into one numeric right-hand side and Jacobian.

    Parameters
    ----------
    plant : AffineSystem
        A single-input model.
    params : mapping of str to float, optional
        Parameter overrides (the plant may run with other values than the
        controller's model).

    Returns
    -------
    PlantFunctions

    Raises
    ------
    ArgumentTypeError
        If ``plant`` is not an :class:`~zdcontrol.AffineSystem`.
    DesignError
        If it has several inputs (the hybrid simulation holds one input so
        far; the message says so).

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> fun = plant_functions(zd.plants.flexible_joint())
    >>> float(fun.rhs(np.zeros(4), 0.0, 1.0)[1])  # Km Kg/(Rm Jh)
    98.3333333333333
    """
    if not isinstance(plant, AffineSystem):
        raise ArgumentTypeError(
            "plant must be a single-input zdcontrol AffineSystem (for example "
            f"zd.plants.flexible_joint()), got {type(plant).__name__}"
        )
    if plant.ninputs != 1:
        require_siso(plant, "the held-input plant functions")
    model = plant.with_params(params) if params else plant
    u = sp.Symbol("_u_held", real=True)
    rhs = model.numeric(model.f + model.G[:, 0] * u)
    jac = rhs.jacobian(model.states)
    xs = sp.IndexedBase("_x", shape=(plant.nstates,))
    sub = {s: xs[i] for i, s in enumerate(plant.states)}
    t = sp.Symbol("_t", real=True)
    rhs_x = rhs.xreplace(sub)
    jac_x = jac.xreplace(sub)
    out_x = model.numeric(model.h).xreplace(sub)
    rhs_f = _compile((xs, t, u), [sp.Float(e) if e.is_Number else e for e in rhs_x])
    flat = [sp.Float(e) if e.is_Number else e for e in jac_x]
    jac_f = _compile((xs, t, u), flat)
    out_f = _compile((xs,), out_x)

    n = plant.nstates

    def rhs_call(x, t, u):
        return np.asarray(rhs_f(x, t, u))

    def jac_call(x, t, u):
        return np.asarray(jac_f(x, t, u)).reshape(n, n)

    return PlantFunctions(rhs_call, jac_call, out_f, plant.state_names)
