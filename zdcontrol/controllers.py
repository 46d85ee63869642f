"""ZD, ZGD and GD tracking controllers as python-control blocks.

All three start from the same derivation (Theorem 1 of the paper). With the
relative degree ``r``, ``a(x) = L_G L_f^{r-1} h`` and the coefficients
``c_k`` of eq. (5), the ZD error equation ``e^{(r)} + c_1 e^{(r-1)} + ... +
c_r e = 0`` reads ``a(x) u + J(x, t) = 0`` (eq. 15) with::

    J(x, t) = L_f^r h + sum_k c_k L_f^{r-k} h - (yd^{(r)} + sum_k c_k yd^{(r-k)})

- ZD (eq. 14): ``u = -J / a``, a static law.
- ZGD (eq. 16): ``du/dt = -eta a (a u + J)``, gradient dynamics on
  ``|a u + J|^2 / 2``; no division, so it survives ``a = 0``.
- GD: the conventional gradient-dynamics controller the paper compares with,
  which uses no time-derivative information of the desired path (see
  :func:`gd_controller`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from .affine import AffineSystem, require_siso
from .blocks import Guard, SymbolicIOSystem
from .exceptions import DBZWarning, DesignError
from .lie import validate_lambdas, zd_coefficients
from .reference import reference_signal_names

__all__ = [
    "ControllerBlock",
    "ZDDesign",
    "gd_controller",
    "zd_controller",
    "zd_design",
    "zgd_controller",
]


@dataclass(frozen=True)
class ZDDesign:
    """The symbolic ingredients shared by the ZD, ZGD and GD laws.

    Build it with :func:`zd_design`. Each parameter is kept as the attribute
    of the same name.

    Parameters
    ----------
    system : AffineSystem
        The model the controller is designed on.
    degree : int
        Relative degree ``r`` (the order of the ZD model).
    lambdas : tuple of float
        The ZD design parameters.
    coefficients : tuple of float
        ``c_1 .. c_r`` of eq. (5).
    decoupling : sympy.Expr
        ``a(x) = L_G L_f^{r-1} h`` (symbolic parameters).
    J : sympy.Expr
        ``J(x, t)`` of eq. (15) (symbolic parameters), in the states and the
        reference symbols ``yd[0] .. yd[r]``.
    reference_symbols : tuple of sympy.Symbol
        ``yd[0] .. yd[r]``.
    case : int
        1 or 2 (see :class:`~zdcontrol.RelativeDegree`).

    Examples
    --------
    With all ``lambda_i = 10`` the coefficients are those of ``(s + 10)^4``:

    >>> import zdcontrol as zd
    >>> design = zd.zd_design(zd.plants.flexible_joint(), 10)
    >>> design.degree, design.case, design.lambdas
    (4, 1, (10.0, 10.0, 10.0, 10.0))
    >>> design.coefficients
    (40.0, 600.0, 4000.0, 10000.0)
    >>> design.reference_symbols
    (yd0, yd1, yd2, yd3, yd4)
    """

    system: AffineSystem
    degree: int
    lambdas: tuple
    coefficients: tuple
    decoupling: sp.Expr
    J: sp.Expr
    reference_symbols: tuple
    case: int

    def numeric(self, expr) -> sp.Expr:
        """Substitute the model's parameter values into an expression.

        Parameters
        ----------
        expr : sympy.Expr

        Returns
        -------
        sympy.Expr
        """
        return self.system.numeric(expr)


def zd_design(system: AffineSystem, lambdas) -> ZDDesign:
    """Derive the ZD ingredients ``a(x)`` and ``J(x, t)`` for a SISO system.

    Parameters
    ----------
    system : AffineSystem
        A single-input single-output model.
    lambdas : float or sequence of float
        ZD design parameters; one per order of the relative degree, or a
        single number to repeat.

    Returns
    -------
    ZDDesign

    Raises
    ------
    DesignError
        If the system has more than one input or the lambdas are invalid.
    RelativeDegreeError
        If the system has no relative degree.

    Examples
    --------
    The nonlinear output ``y2 = x1^2 + x3^2`` has relative degree 2, Case II;
    the coefficients are those of ``(s + 5)^2``:

    >>> from zdcontrol.plants import flexible_joint
    >>> design = zd_design(flexible_joint(output="nonlinear"), 5)
    >>> design.degree, design.case, design.coefficients
    (2, 2, (10.0, 25.0))
    >>> design.decoupling
    2*K_g*K_m*(x1 - x3)/(J_h*R_m)
    >>> zd_design(flexible_joint(), [1.0, 2.0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.DesignError: ...
    """
    require_siso(system, "a ZD design")
    rd = system.relative_degree()
    r = rd.degree
    lams = validate_lambdas(lambdas, r)
    c = zd_coefficients(lams)
    yd = sp.symbols(f"yd0:{r + 1}", real=True)
    plant_part = system.lie_f(r) + sum(
        ck * system.lie_f(r - k) for k, ck in enumerate(c, start=1)
    )
    ref_part = yd[r] + sum(ck * yd[r - k] for k, ck in enumerate(c, start=1))
    return ZDDesign(
        system, r, lams, c, rd.decoupling, plant_part - ref_part, yd, rd.case
    )


def _check_eta(eta) -> float:
    try:
        value = float(eta)
    except (TypeError, ValueError) as exc:
        raise DesignError(f"eta must be a number, got {eta!r}") from exc
    if not (math.isfinite(value) and value > 0):
        raise DesignError(
            f"eta must be finite and > 0 (it is the gradient-dynamics gain), got {eta}"
        )
    return value


def _block(
    design: ZDDesign,
    name: str,
    law: sp.Expr,
    *,
    state: sp.Symbol | None = None,
    guards: Sequence[Guard] = (),
    kind: str,
    u0: float = 0.0,
) -> ControllerBlock:
    system = design.system
    inputs = [*system.states, *design.reference_symbols]
    input_names = [*system.state_names, *reference_signal_names(design.degree)]
    numeric_law = design.numeric(law)
    block = ControllerBlock(
        states=[state] if state is not None else [],
        inputs=inputs,
        dynamics=[numeric_law] if state is not None else [],
        outputs=[state if state is not None else numeric_law],
        state_names=["u"] if state is not None else None,
        input_names=input_names,
        output_names=["u"],
        name=name,
        guards=[
            Guard(
                design.numeric(g.expr),
                g.tol,
                g.description,
                design.numeric(g.numerator),
                g.max_ratio,
            )
            for g in guards
        ],
        guard_state_slice=slice(0, system.nstates),
    )
    block.design = design
    block.kind = kind
    block.law = law
    block.x0 = {"u": float(u0)} if state is not None else {}
    return block


class ControllerBlock(SymbolicIOSystem):
    """A ZD, ZGD or GD controller block (a :class:`SymbolicIOSystem`).

    Build it with :func:`zd_controller`, :func:`zgd_controller` or
    :func:`gd_controller`, which set the attributes below.

    Parameters
    ----------
    **kwargs
        The keywords of :class:`SymbolicIOSystem` (``states``, ``inputs``,
        ``dynamics``, ``outputs``, ``params``, ...).

    Attributes
    ----------
    kind : str
        ``"zd"``, ``"zgd"`` or ``"gd"``.
    law : sympy.Expr
        The control law (``u`` for ZD, ``du/dt`` otherwise) with the model's
        parameters kept symbolic.
    design : ZDDesign
        The derivation it comes from.
    x0 : dict
        Default initial state (``{"u": u0}`` for the dynamic controllers).

    Examples
    --------
    >>> import zdcontrol as zd
    >>> ctrl = zd.zgd_controller(zd.plants.flexible_joint(), 10, eta=1e-5)
    >>> isinstance(ctrl, zd.ControllerBlock), ctrl.kind, ctrl.x0
    (True, 'zgd', {'u': 0.0})
    >>> ctrl.input_labels
    ['x1', 'x2', 'x3', 'x4', 'yd[0]', 'yd[1]', 'yd[2]', 'yd[3]', 'yd[4]']
    >>> ctrl.state_labels, ctrl.output_labels, ctrl.design.degree
    (['u'], ['u'], 4)
    """

    def _repr_latex_(self) -> str:
        lhs = "u" if self.kind == "zd" else r"\dot{u}"
        return rf"${lhs} = {sp.latex(self.law)}$"


def zd_controller(
    system: AffineSystem,
    lambdas,
    name: str = "zd",
    tol: float = 1e-6,
    umax: float = 1e6,
) -> ControllerBlock:
    """The ZD tracking controller of order ``r`` (eq. 14) as a static block.

    ``u = -J(x, t) / a(x)`` with ``a = L_G L_f^{r-1} h`` and ``J`` from
    eq. (15). Along any trajectory the tracking error then obeys
    ``e^{(r)} + c_1 e^{(r-1)} + ... + c_r e = 0``, whose characteristic roots
    are ``-lambda_i`` (Theorem 2).

    Parameters
    ----------
    system : AffineSystem
        The model the controller is designed on (its parameter values are
        baked into the block, so the plant may run with other values).
    lambdas : float or sequence of float
        One positive value per order (or one number, repeated).
    name : str, default "zd"
        Block name.
    tol : float, default 1e-6
        The block raises :class:`~zdcontrol.SingularityError` when
        ``|a(x)| < tol`` during a simulation.
    umax : float, default 1e6
        It also raises it when the law would exceed ``umax`` in magnitude:
        near the DBZ set ``|u|`` grows like ``1/|a|`` and a trajectory may
        approach the set without ever reaching ``tol``.

    Returns
    -------
    ControllerBlock
        Inputs: the plant's state names, then ``yd[0] .. yd[r]``; output
        ``u``; no states. Attributes ``law`` (symbolic), ``design``
        (:class:`ZDDesign`) and ``kind`` (``"zd"``).

    Raises
    ------
    DesignError
        On a wrong number of lambdas, a lambda <= 0, or a multi-input model.
    RelativeDegreeError
        If the output has no relative degree.

    Warns
    -----
    DBZWarning
        For a Case II system, where ``a(x)`` vanishes on the DBZ set.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> ctrl = zd_controller(flexible_joint(), [10, 10, 10, 10])
    >>> ctrl.input_labels[-1], ctrl.output_labels
    ('yd[4]', ['u'])
    """
    design = zd_design(system, lambdas)
    if not (math.isfinite(tol) and tol > 0):
        raise DesignError(f"tol must be finite and > 0, got {tol}")
    if not umax > 0:
        raise DesignError(f"umax must be > 0, got {umax}")
    rd = system.relative_degree()
    if design.case == 2:
        warnings.warn(
            f"the ZD law for {system.name} divides by L_G L_f^{design.degree - 1} h "
            f"= {design.decoupling}, which vanishes on {rd.dbz_set} (the DBZ "
            "problem); a simulation reaching it raises SingularityError. "
            "Consider zgd_controller.",
            DBZWarning,
            stacklevel=2,
        )
    law = -design.J / design.decoupling
    guard = Guard(
        design.decoupling, tol, f"L_G L_f^{design.degree - 1} h", design.J, umax
    )
    return _block(design, name, law, guards=[guard], kind="zd")


def zgd_controller(
    system: AffineSystem,
    lambdas,
    eta: float,
    u0: float = 0.0,
    name: str = "zgd",
) -> ControllerBlock:
    """The ZGD tracking controller (eq. 16) as a block with one state ``u``.

    ``du/dt = -eta a(x) (a(x) u + J(x, t))``: gradient dynamics on the energy
    ``|a u + J|^2 / 2`` of the ZD equation (15). It never divides by
    ``a(x)``, so it keeps running through the DBZ set; away from it ``u``
    converges to the ZD law at the rate ``eta a(x)^2``, and the tracking
    error is bounded as in Theorem 3.

    Parameters
    ----------
    system : AffineSystem
        The model the controller is designed on.
    lambdas : float or sequence of float
        ZD design parameters (one per order, or one number repeated).
    eta : float
        Gradient gain, > 0. Large values make the loop stiff: use an
        implicit solver (Radau/BDF).
    u0 : float, default 0.0
        Initial control value (the default initial state of the block).
    name : str, default "zgd"
        Block name.

    Returns
    -------
    ControllerBlock
        Inputs as :func:`zd_controller`; state ``u``; output ``u``.

    Raises
    ------
    DesignError
        On invalid lambdas or eta <= 0.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> ctrl = zgd_controller(flexible_joint(output="nonlinear"), [5, 5], eta=1e3)
    >>> ctrl.state_labels
    ['u']
    """
    return _gradient_controller(system, lambdas, eta, u0, name, "zgd")


def gd_controller(
    system: AffineSystem,
    lambdas,
    eta: float,
    u0: float = 0.0,
    name: str = "gd",
) -> ControllerBlock:
    """The conventional gradient-dynamics (GD) controller of Figures 3e-f, 5e.

    The paper compares ZD with a "GD controller" it does not define. In the
    ZD literature (Zhang et al.), what separates zeroing dynamics from
    conventional gradient dynamics on a time-varying problem is that GD uses
    no time-derivative information of the time-varying target: it follows the
    negative gradient of a squared residual in which the target is frozen at
    each instant. Applied to the ZD equation (15), this gives::

        du/dt = -eta a(x) (a(x) u + J0(x, yd))
        J0 = L_f^r h + sum_k c_k L_f^{r-k} h - c_r yd

    i.e. the ZGD law with the desired path's derivatives ``yd^{(1)} ..
    yd^{(r)}`` left out. For a constant set point it converges like ZGD; for
    a moving path it lags and its error keeps oscillating around zero, which
    is the behaviour the paper reports for its GD runs.

    Parameters
    ----------
    system : AffineSystem
        The model the controller is designed on.
    lambdas : float or sequence of float
        ZD design parameters.
    eta : float
        Gradient gain, > 0.
    u0 : float, default 0.0
        Initial control value.
    name : str, default "gd"
        Block name.

    Returns
    -------
    ControllerBlock
        Same inputs as :func:`zd_controller` (it reads only ``yd[0]`` of the
        reference); state ``u``; output ``u``.

    Raises
    ------
    DesignError
        On invalid lambdas or eta <= 0.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> ctrl = gd_controller(flexible_joint(), 10, eta=1e-5)
    >>> ctrl.kind
    'gd'
    """
    return _gradient_controller(system, lambdas, eta, u0, name, "gd")


def _gradient_controller(system, lambdas, eta, u0, name, kind) -> ControllerBlock:
    """``du/dt = -eta a (a u + J)``; for GD, J without the path's derivatives."""
    eta = _check_eta(eta)
    design = zd_design(system, lambdas)
    J = design.J
    if kind == "gd":
        J = J.subs({s: 0 for s in design.reference_symbols[1:]})
    u = sp.Symbol("u_" + name, real=True)
    a = design.decoupling
    law = -eta * a * (a * u + J)
    return _block(design, name, law, state=u, kind=kind, u0=u0)
