"""The guards of the dividing ZD laws: their limits, advice and warning.

A ZD law divides by ``a(x) = L_G L_f^{r-1} h`` (one input and one output),
``det A`` or ``det(A A^T)``. Its block watches that divisor: a simulation
raises :class:`~zdcontrol.SingularityError` when ``|divisor| < tol`` or when
a command ``|u_j|`` would exceed ``umax``. The defaults are relative to the
model's scale (so that the same plant in other units behaves the same):

- ``tol = 1e-6 s_d``, with ``s_d`` the typical size
  (:func:`~zdcontrol.symbolic.scale.typical_size`, the median magnitude) of
  the divisor over the model's seeded
  :meth:`~zdcontrol.model.base.Model.sample_states`, the states at which the
  structure analysis decides its couplings and rank;
- ``umax = inf`` in Case I (the divisor never vanishes, so the law cannot
  blow up by division; a large command is not a singularity), else ``umax =
  1e6 s_u``, with ``s_u`` the median over the same states of the largest
  ``|u_j|`` of the law with the reference and the law's own states at zero.

Explicit values are kept as given.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import sympy as sp

from ..design.terms import numeric_terms
from ..exceptions import DBZWarning
from ..model.structure import divisor_name
from ..symbolic.iosys import TIME
from ..symbolic.names import lambdify
from ..symbolic.scale import typical_size

__all__ = ["advice", "derived_limits", "warn_dbz"]

#: The relative tolerance and command bound of the defaults.
TOL_SCALE, UMAX_SCALE = 1e-6, 1e6


def _where(design) -> str:
    vrd = design.structure
    square = design.system.ninputs == len(design.outputs) == 1
    label = "the DBZ set" if square else "the MIMO DBZ set, where A loses rank"
    if design.case == 2 and vrd.singular_set is None:
        return f"which vanishes at some states ({vrd.statement}; {label})"
    if design.case == 2:
        return f"which vanishes on {vrd.singular_set} ({label})"
    return f"which may vanish (undecided: {vrd.statement}; {label})"


def _shown(design) -> str:
    """`` = <determinant>`` of a symbolic model; nothing for a numeric one."""
    if not design.system.symbolic:
        return ""
    return f" = {design.structure.determinant}"


def advice(design) -> str:
    """What a tripped guard advises, from the model's Case.

    Parameters
    ----------
    design : ZDDesign

    Returns
    -------
    str

    Examples
    --------
    >>> import zdcontrol as zd
    >>> advice(zd.zd_design(zd.plants.flexible_joint(), 10))[:60]
    'L_G L_f^3 h never vanishes for plant (Case I), so this is no'
    """
    what = divisor_name(design.degrees, design.system.ninputs)
    if design.case == 1:
        return (
            f"{what} never vanishes for {design.system.name} (Case I), so this is "
            "no singular point: the command grew beyond umax or the divisor fell "
            "below tol. Raise umax or lower tol (the defaults scale with the "
            "model), lower the lambdas, or start closer to the path."
        )
    return (
        f"{what}{_shown(design)}, {_where(design)}: use "
        "zgd_controller, zg_controller or regularized_zd_controller, which do "
        "not divide by it, or start away from that set."
    )


def warn_dbz(design, law: str, stacklevel: int = 3) -> None:
    """Warn (:class:`~zdcontrol.DBZWarning`) if a dividing law's divisor may vanish.

    Parameters
    ----------
    design : ZDDesign
    law : str
        The law, for the message (``"ZD law"``).
    stacklevel : int, default 3
        For :func:`warnings.warn`.
    """
    if design.case == 1:
        return
    what = divisor_name(design.degrees, design.system.ninputs)
    warnings.warn(
        f"the {law} for {design.system.name} divides by {what}"
        f"{_shown(design)}, {_where(design)}; a simulation "
        "reaching it raises SingularityError. Consider zgd_controller, "
        "zg_controller or regularized_zd_controller.",
        DBZWarning,
        stacklevel=stacklevel,
    )


def _size(values) -> float:
    value = typical_size(values)
    return value if value > 0 and math.isfinite(value) else 1.0


def _symbolic_samples(design, value, commands: bool) -> list:
    system = design.system
    zero = {s: 0 for group in design.outputs for s in group.reference_symbols}
    zero[TIME] = 0
    exprs = [value.divisor, *(value.numerators if commands else ())]
    exprs = [design.numeric(sp.sympify(e)).xreplace(zero) for e in exprs]
    stray = set().union(*(e.free_symbols for e in exprs)) - set(system.states)
    exprs = [e.xreplace(dict.fromkeys(stray, 0)) for e in exprs]
    function = lambdify(list(system.states), exprs, "numpy")
    out = []
    for x in system.sample_states():
        with np.errstate(all="ignore"):
            try:
                d, *nums = (float(v) for v in function(*x))
            except (ArithmeticError, ValueError, TypeError):
                continue
        out.append((d, nums))
    return out


def _numeric_samples(design, program, algebra, nstates: int, commands: bool) -> list:
    system = design.system
    out = []
    for x in system.sample_states():
        refs = tuple(tuple(0.0 for _ in range(o.degree + 1)) for o in design.outputs)
        terms = numeric_terms(system, x, design.degrees, refs, (0.0,) * nstates)
        with np.errstate(all="ignore"):
            value = program(design, terms, algebra)
        nums = [float(v) for v in value.numerators] if commands else []
        out.append((float(value.divisor), nums))
    return out


def derived_limits(design, tol, umax, samples) -> tuple[float, float]:
    """``(tol, umax)``: the given ones, or the defaults of the module docstring.

    Parameters
    ----------
    design : ZDDesign
        Its Case decides ``umax``.
    tol, umax : float or None
        Given values (None: derive).
    samples : callable
        ``commands -> [(divisor, [numerators]), ...]`` at the sample states
        (the numerators only when ``commands`` is true).

    Returns
    -------
    tuple of float
    """
    if umax is None and design.case == 1:
        umax = math.inf
    if tol is not None and umax is not None:
        return tol, umax
    data = samples(umax is None)
    if tol is None:
        tol = TOL_SCALE * _size([d for d, _ in data])
    if umax is None:
        peaks = [max(abs(n / d) for n in nums) for d, nums in data if d and nums]
        umax = UMAX_SCALE * _size(peaks)
    return tol, umax


def symbolic_samples(design, value):
    """The sampler of :func:`derived_limits` for a symbolic law value.

    Parameters
    ----------
    design : ZDDesign
    value : LawValue
        With sympy ``divisor`` and ``numerators``.

    Returns
    -------
    callable
    """
    return lambda commands: _symbolic_samples(design, value, commands)


def numeric_samples(design, program, algebra, nstates: int):
    """The sampler of :func:`derived_limits` for a numeric model.

    Parameters
    ----------
    design : ZDDesign
    program : Law
    algebra : Algebra
    nstates : int
        The law's own states (set to zero).

    Returns
    -------
    callable
    """
    return lambda commands: _numeric_samples(
        design, program, algebra, nstates, commands
    )
