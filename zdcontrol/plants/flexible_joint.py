"""The single-link manipulator with a flexible joint, eqs. (17)-(18)."""

from __future__ import annotations

from collections.abc import Mapping

import sympy as sp

from ..base.validation import override_values
from ..exceptions import ModelError
from ..model.affine import AffineSystem

__all__ = ["TABLE1", "flexible_joint"]

#: Table 1 of the paper (SI units). ``g`` is the signed acceleration of gravity
#: along the upward vertical, -9.81 m/s^2 as printed (not its magnitude): with
#: it, ``m g h sin(x1 + x3) / J_l`` is the gravity torque on the link.
TABLE1: dict[str, float] = {
    "K_s": 1.61,
    "J_h": 0.0021,
    "J_l": 0.0059,
    "K_m": 0.00767,
    "K_g": 70.0,
    "R_m": 2.6,
    "m": 0.403,
    "g": -9.81,
    "h": 0.06,
}


def flexible_joint(
    params: Mapping[str, float] | None = None,
    output: str | sp.Expr = "linear",
    name: str = "plant",
) -> AffineSystem:
    """The paper's flexible-joint manipulator as an :class:`AffineSystem`.

    The model is eq. (17): ``x1`` is the hub angle, ``x3`` the joint
    deflection, ``x2`` and ``x4`` their rates, ``u`` the motor voltage::

        x1' = x2
        x2' = Ks/Jh x3 - Km^2 Kg^2/(Rm Jh) x2 + Km Kg/(Rm Jh) u
        x3' = x4
        x4' = -Ks/Jh x3 + Km^2 Kg^2/(Rm Jh) x2 - Km Kg/(Rm Jh) u
              - Ks/Jl x3 + m g h/Jl sin(x1 + x3)

    The parameters default to Table 1 (:data:`TABLE1`):

    ======  ==========  ===========================================
    name    value       meaning (SI units)
    ======  ==========  ===========================================
    K_s     1.61        joint stiffness (N m/rad)
    J_h     0.0021      hub inertia (kg m^2)
    J_l     0.0059      load (link) inertia (kg m^2)
    K_m     0.00767     motor constant (N m/A = V s/rad)
    K_g     70          gear ratio
    R_m     2.6         motor resistance (Ohm)
    m       0.403       link mass (kg)
    g       -9.81       gravity, signed along the upward vertical (m/s^2)
    h       0.06        height of the link's centre of mass (m)
    ======  ==========  ===========================================

    **Sign convention of g.** Table 1 prints ``g = -9.81``: ``g`` is the
    acceleration of gravity as a signed number along the upward vertical, not
    its magnitude. With it the term ``m g h sin(x1 + x3) / J_l`` pulls the
    link back towards ``x1 + x3 = 0``: the link angle ``x1 + x3`` is measured
    from the downward vertical, where the link hangs at rest. That is why
    ``g >= 0`` is refused: it would turn gravity upwards (the link balanced
    upright, another plant). On the Moon, give ``g=-1.62``. The arms of
    :mod:`zdcontrol.plants.arms` use the magnitude ``g = 9.81`` instead, as
    their textbook does.

    Parameters
    ----------
    params : mapping of str to float, optional
        Overrides of Table 1 (``K_s, J_h, J_l, K_m, K_g, R_m, m, g, h``).
    output : {"linear", "nonlinear"} or sympy.Expr or str, default "linear"
        ``"linear"`` is ``y1 = x1 + x3`` (relative degree 4),
        ``"nonlinear"`` is ``y2 = x1**2 + x3**2`` (relative degree 2); any
        expression of ``x1..x4`` is accepted too.
    name : str, default "plant"
        The system (and block) name.

    Returns
    -------
    AffineSystem
        The four-state plant with Table 1's parameters as its defaults
        (overridable per run through ``params=``).

    Raises
    ------
    ArgumentError
        For an unknown parameter name or a NaN/inf value.
    ArgumentTypeError
        For a value that is not a real number (``K_s="1.61"``).
    ModelError
        For a Table 1 parameter other than ``g`` that is not > 0, ``g >= 0``
        (the sign convention above), or an output that uses symbols other
        than the states and parameters.
    ExpressionError
        For an output string outside the whitelist of
        :func:`~zdcontrol.symbolic.parsing.parse_expression`.

    Examples
    --------
    >>> plant = flexible_joint()
    >>> plant.relative_degree().degree
    4
    """
    x1, x2, x3, x4 = sp.symbols("x1:5", real=True)
    Ks, Jh, Jl, Km, Kg, Rm, m, h = sp.symbols(
        "K_s J_h J_l K_m K_g R_m m h", positive=True
    )
    g = sp.Symbol("g", negative=True)
    values = override_values(TABLE1, params, "the parameters of flexible_joint")
    symbols = {
        "K_s": Ks,
        "J_h": Jh,
        "J_l": Jl,
        "K_m": Km,
        "K_g": Kg,
        "R_m": Rm,
        "m": m,
        "g": g,
        "h": h,
    }
    for key in ("K_s", "J_h", "J_l", "K_m", "K_g", "R_m", "m", "h"):
        if not values[key] > 0:
            raise ModelError(f"{key} must be > 0 (Table 1 sign convention)")
    if not values["g"] < 0:
        fix = -abs(values["g"]) if values["g"] else -9.81
        raise ModelError(
            f"g must be < 0, got g={values['g']!r}: g is gravity signed along the "
            f"upward vertical (Table 1 prints g = -9.81); give g={fix!r}"
        )

    k_back = Km**2 * Kg**2 / (Rm * Jh)
    k_in = Km * Kg / (Rm * Jh)
    f = [
        x2,
        Ks / Jh * x3 - k_back * x2,
        x4,
        -Ks / Jh * x3 + k_back * x2 - Ks / Jl * x3 + m * g * h / Jl * sp.sin(x1 + x3),
    ]
    G = [0, k_in, 0, -k_in]
    if isinstance(output, str) and output in ("linear", "nonlinear"):
        hexpr: sp.Expr | str = x1 + x3 if output == "linear" else x1**2 + x3**2
    else:
        hexpr = output
    return AffineSystem(
        [x1, x2, x3, x4],
        f,
        G,
        hexpr,
        {symbols[k]: v for k, v in values.items()},
        name=name,
    )
