"""The paper's Figures 3-8 as scenarios, with every choice in one place.

Each :class:`FigureScenario` holds what one figure needs: the plant and its output,
the controller(s), the desired path, the lambdas, eta, the initial state, the
horizon and the solver settings, and, in :attr:`FigureScenario.reasons`, why each
value was chosen where the paper is silent (it gives lambda only for
Figure 4, and no eta, initial state or horizon at all). :data:`SCENARIOS`
maps ``"figure3"`` .. ``"figure8"`` to them; :mod:`zdcontrol.paper.runner`
runs them.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import control as ct
import numpy as np

from ..base.docstrings import FIELDS, shared
from ..blocks.controllers import (
    ControllerBlock,
    gd_controller,
    zd_controller,
    zgd_controller,
)
from ..blocks.loop import closed_loop
from ..blocks.reference import reference
from ..exceptions import DesignError, PathRangeWarning
from ..model.affine import AffineSystem
from ..plants import flexible_joint
from ..sim.options import Method

__all__ = [
    "PATHS",
    "SCENARIOS",
    "ControllerSpec",
    "FigureScenario",
    "SolverSettings",
    "feasible_variant",
]

#: The paper's desired paths (Section 5), as sympy-parsable strings in ``t``.
PATHS: dict[str, str] = {
    "y1d,s1": "pi*sin(t)/4 + pi/4",
    "y1d,s2": "sin(t)*exp(-t/20)",
    "y2d,s1": "sin(0.1*pi*t)*cos(0.2*pi*t)",
    "y2d,s2": "sin(0.5*t)*exp(-t/5)",
}

#: Offset and scale of the feasible variants of the y2 paths (not in the
#: paper): ``0.5 + 0.25 * y2d`` stays in [0.25, 0.75], inside the range of
#: ``y2 = x1^2 + x3^2`` and away from ``y2 = 0``, where ``x1 = x3 = 0`` and the
#: decoupling term ``a(x) ~ (x1 - x3)`` must vanish.
VARIANT_OFFSET, VARIANT_SCALE = 0.5, 0.25


@shared(fields=FIELDS)
@dataclass(frozen=True)
class SolverSettings:
    """Integration settings of a scenario.

    %(fields)s
    method : str, default "LSODA"
        :func:`~zdcontrol.simulate` method.
    rtol, atol : float, default 1e-9, 1e-11
        Tolerances.
    dt : float, default 0.01
        Output sample spacing (s); the solver's steps are adaptive.

    Examples
    --------
    >>> SolverSettings()
    SolverSettings(method='LSODA', rtol=1e-09, atol=1e-11, dt=0.01)
    >>> SCENARIOS["figure3"].quick().solver.dt
    0.02
    """

    method: Method = "LSODA"
    rtol: float = 1e-9
    atol: float = 1e-11
    dt: float = 0.01


@shared(fields=FIELDS)
@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a scenario.

    %(fields)s
    kind : {"zd", "zgd", "gd"}
        Which law: :func:`~zdcontrol.zd_controller`,
        :func:`~zdcontrol.zgd_controller` or :func:`~zdcontrol.gd_controller`.
    lambdas : float or tuple of float
        ZD design parameters (one value is repeated over the relative degree).
    eta : float, optional
        Gradient gain (ZGD and GD only).
    u0 : float, default 0.0
        Initial control value (ZGD and GD only).

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> spec = ControllerSpec("zgd", 5.0, eta=10.0)
    >>> block = spec.build(flexible_joint(output="nonlinear"))
    >>> block.design.kind, block.name, block.x0, block.input_labels[-3:]
    ('zgd', 'zgd', {'u': 0.0}, ['yd[0]', 'yd[1]', 'yd[2]'])
    >>> ControllerSpec("gd").build(flexible_joint())
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.DesignError: a GD controller needs eta
    """

    kind: str
    lambdas: float | tuple = 10.0
    eta: float | None = None
    u0: float = 0.0

    def build(self, system: AffineSystem, name: str | None = None) -> ControllerBlock:
        """Build the controller block for a model.

        Parameters
        ----------
        system : AffineSystem
            The model the controller is designed on.
        name : str, optional
            Block name (default: the kind).

        Returns
        -------
        ControllerBlock

        Raises
        ------
        DesignError
            For an unknown kind, or a missing eta for ZGD/GD.
        """
        name = name or self.kind
        if self.kind == "zd":
            return zd_controller(system, self.lambdas, name=name)
        if self.kind not in ("zgd", "gd"):
            raise DesignError(f"unknown controller kind {self.kind!r}")
        if self.eta is None:
            raise DesignError(f"a {self.kind.upper()} controller needs eta")
        make = zgd_controller if self.kind == "zgd" else gd_controller
        return make(system, self.lambdas, eta=self.eta, u0=self.u0, name=name)


@functools.lru_cache(maxsize=32)
def _shared_reference(path: str, order: int):
    """The reference block of ``path`` up to derivative ``order``, built once."""
    return reference(path, order)


def _wired(system: AffineSystem, ctrl: ControllerBlock, path: str):
    """``ctrl`` on ``system`` following ``path`` (range warnings left to the report)."""
    ref = _shared_reference(path, ctrl.design.degree)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PathRangeWarning)
        return closed_loop(system, ctrl, ref)


@functools.lru_cache(maxsize=8)
def _shared_plant(output: str) -> AffineSystem:
    """The flexible-joint model with ``output``, built once."""
    return flexible_joint(output=output)


@functools.lru_cache(maxsize=64)
def _shared_design(output: str, spec: ControllerSpec) -> ControllerBlock:
    """The controller of ``spec`` on the plant with ``output``, derived once."""
    return spec.build(_shared_plant(output))


@functools.lru_cache(maxsize=64)
def _shared_loop(output: str, path: str, spec: ControllerSpec):
    """The loop of ``spec`` on ``output`` following ``path``, built once."""
    return _wired(_shared_plant(output), _shared_design(output, spec), path)


@dataclass(frozen=True)
class FigureScenario:
    """Everything one of the paper's figures needs.

    Each parameter is kept as the attribute of the same name; :data:`SCENARIOS`
    holds the paper's.

    Parameters
    ----------
    key : str
        ``"figure3"`` .. ``"figure8"`` (or a variant's key).
    title : str
        What the figure shows.
    output : {"linear", "nonlinear"}
        ``y1 = x1 + x3`` or ``y2 = x1^2 + x3^2``.
    path_name : str
        The paper's name of the desired path (``"y1d,s1"``...).
    path : str
        The desired path, in ``t``.
    controllers : tuple of ControllerSpec
        The controllers run on this scenario (the first is the figure's
        main one; GD is the comparison of Figures 3 and 5).
    x0 : dict
        Initial plant state by name (missing states are 0).
    horizon : float
        Final time (s).
    t_transient : float
        Start of the steady-state window for residuals (s).
    tol : float
        Band of the convergence (settling) time.
    solver : SolverSettings
        Integration settings.
    claim : str
        What the paper says about the figure.
    reasons : dict of str to str
        Why each value the paper leaves open was chosen.
    in_paper : bool
        False for the feasible variants added by this reproduction.
    n_initial : int
        Number of random initial states (Figure 4), else 0.
    seed : int
        Seed of those initial states.
    lambda_values : tuple of float
        The lambdas compared (Figure 4).
    eta_sweep : tuple of float
        Gains of a sensitivity sweep of the main ZGD controller (Figures 7-8).
    divergence_bound : float
        A run is declared diverged when a state (rad, rad/s) or ``u`` (V)
        exceeds this magnitude.

    Examples
    --------
    >>> sc = SCENARIOS["figure3"]
    >>> sc.output, sc.path_name, sc.path
    ('linear', 'y1d,s1', 'pi*sin(t)/4 + pi/4')
    >>> [spec.kind for spec in sc.controllers]
    ['zd', 'gd']
    >>> sc.horizon, len(sc.timepts()), sc.quick().horizon
    (20.0, 2001, 8.0)
    >>> sc.loop(sc.controllers[0]).output_labels
    ['y', 'yd', 'e', 'u', 'x1', 'x2', 'x3', 'x4']
    """

    key: str
    title: str
    output: str
    path_name: str
    path: str
    controllers: tuple
    x0: Mapping = field(default_factory=dict)
    horizon: float = 20.0
    t_transient: float = 5.0
    tol: float = 1e-3
    solver: SolverSettings = field(default_factory=SolverSettings)
    claim: str = ""
    reasons: Mapping = field(default_factory=dict)
    in_paper: bool = True
    n_initial: int = 0
    seed: int = 0
    lambda_values: tuple = ()
    eta_sweep: tuple = ()
    divergence_bound: float = 1e3

    def plant(self) -> AffineSystem:
        """The flexible-joint manipulator with this scenario's output.

        One model per output in a process (its derivations, such as the
        relative degree, are then made once): treat it as read-only.

        Returns
        -------
        AffineSystem
        """
        return _shared_plant(self.output)

    def reference(self, order: int):
        """The desired path as a reference block of a given order.

        Parameters
        ----------
        order : int
            Highest derivative (the relative degree).

        Returns
        -------
        SymbolicIOSystem
        """
        return reference(self.path, order)

    def loop(self, spec: ControllerSpec, system: AffineSystem | None = None):
        """The closed loop of one controller on this scenario.

        Without ``system``, the loop is built once per output, path and
        controller in a process and shared (its design is derived once):
        treat it as read-only.

        Parameters
        ----------
        spec : ControllerSpec
            The controller.
        system : AffineSystem, optional
            The plant model (default :meth:`plant`).

        Returns
        -------
        control.InterconnectedSystem
        """
        if system is None:
            return _shared_loop(self.output, self.path, spec)
        return self.closed_loop(system, spec.build(system))

    def closed_loop(self, system, ctrl) -> ct.InterconnectedSystem:
        """The loop of ``ctrl`` on ``system`` with this scenario's path.

        The paper's y2 paths leave the range ``y2 >= 0`` of the nonlinear
        output (Figures 6-8): the report measures and states where (the
        feasibility entries), so :class:`~zdcontrol.PathRangeWarning` is not
        repeated here.

        Parameters
        ----------
        system : AffineSystem
            The plant model.
        ctrl : ControllerBlock
            The controller.

        Returns
        -------
        control.InterconnectedSystem
        """
        return _wired(system, ctrl, self.path)

    def timepts(self, horizon: float | None = None) -> np.ndarray:
        """Output sample times ``0, dt, ..., horizon``.

        Parameters
        ----------
        horizon : float, optional
            Final time (default :attr:`horizon`).

        Returns
        -------
        numpy.ndarray
        """
        horizon = self.horizon if horizon is None else horizon
        n = round(horizon / self.solver.dt)
        return np.linspace(0.0, horizon, n + 1)

    def quick(self) -> FigureScenario:
        """The reduced version used by ``zdcontrol reproduce --quick``.

        Shorter horizons (still past :attr:`t_transient`), coarser samples,
        fewer random initial states and no eta sweep.

        Returns
        -------
        FigureScenario
        """
        horizon = min(self.horizon, QUICK_HORIZON.get(self.key, self.horizon))
        reasons = dict(self.reasons)
        reasons["horizon"] = f"{reasons.get('horizon', '')} Quick mode: {horizon:g} s."
        return replace(
            self,
            horizon=horizon,
            reasons=reasons,
            solver=replace(self.solver, dt=max(self.solver.dt, 0.02)),
            n_initial=min(self.n_initial, 8),
            eta_sweep=(),
        )


def _variant(path_name: str) -> str:
    return f"{VARIANT_OFFSET} + {VARIANT_SCALE}*({PATHS[path_name]})"


#: Quick-mode horizons (s): every run still passes its transient window.
QUICK_HORIZON = {
    "figure3": 8.0,
    "figure4": 6.0,
    "figure5": 8.0,
    "figure6": 6.0,
    "figure7": 10.0,
    "figure8": 10.0,
}

_LINEAR_REASONS = {
    "lambdas": "lambda = 10 for all four orders: the paper gives no value for "
    "Figures 3 and 5; 10 is the larger of the two values of its Figure 4, so "
    "the run doubles as Figure 4b with one initial state.",
    "x0": "x = 0: the manipulator at rest, hub and joint undeflected; the "
    "paper gives no initial state.",
    "horizon": "20 s: more than three periods of sin(t), long enough to show the "
    "steady state after the transient (the paper gives no horizon).",
    "t_transient": "5 s: with lambda = 10 the exact error (Theorem 2) is "
    "below 1e-15 of its initial size by then.",
    "solver": "LSODA, rtol 1e-9, atol 1e-11: the steady-state residual of a ZD "
    "loop is pure integration error (the error ODE has e = 0 as its solution), "
    "so the tolerance sets the residual; the report shows a tolerance sweep.",
    "gd": "GD as defined in zdcontrol.blocks.controllers.gd_controller (the ZGD law "
    "without the desired path's derivatives), same lambdas, eta = 1e-5: "
    "eta*a^2 = 7.2e3 1/s, so u follows the frozen-target minimiser within a "
    "millisecond and what remains is the missing derivative information "
    "(the report shows that 1e-6 .. 1e-4 give the same error).",
    "tol": "1e-3 rad: the convergence band of the settling times.",
}

_NONLINEAR_REASONS = {
    "lambdas": "lambda = 5 for both orders: the paper gives none; 5 is the "
    "smaller value of its Figure 4.",
    "x0": "x1 = 0.5 rad, others 0: off the DBZ set x1 = x3 (at x = 0 the "
    "decoupling term is 0, ZD cannot start and ZGD stays at rest forever "
    "since du/dt = 0 there); the paper gives no initial state.",
    "horizon": "20 s: one full period of sin(0.1 pi t) cos(0.2 pi t) and four "
    "time constants of exp(-t/5).",
    "t_transient": "5 s: residuals are measured on the feasible part of "
    "[5 s, horizon] only.",
    "solver": "LSODA, rtol 1e-8, atol 1e-10, integrated in 0.25 s pieces: "
    "a run is stopped (and reported as diverged) as soon as a state or u "
    "exceeds 1e3 in magnitude, far outside any physical range of this "
    "manipulator.",
    "tol": "1e-3: the convergence band of the settling times.",
}

_ZGD_REASONS = {
    "eta": "eta = 10: the paper gives none; on the feasible variant it gives a "
    "steady-state error of a few 1e-5, the accuracy the paper claims (about "
    "1e-4). The report also sweeps eta over 0.01 .. 100.",
    "u0": "u(0) = 0 V.",
    "variant": f"not in the paper: y2d = {VARIANT_OFFSET} + {VARIANT_SCALE} * the "
    "paper's path, which stays in [0.25, 0.75], inside the range of y2 and "
    "away from y2 = 0 (where x1 = x3 = 0 and a(x) vanishes), so that the "
    "ZGD behaviour and the Theorem 3 bound can be seen.",
}


def _figure(key, title, output, path_name, **kw) -> FigureScenario:
    """A figure's scenario on one of the paper's paths (:data:`PATHS`)."""
    return FigureScenario(
        key=key,
        title=title,
        output=output,
        path_name=path_name,
        path=PATHS[path_name],
        **kw,
    )


def _linear(key, title, path_name, claim) -> FigureScenario:
    return _figure(
        key,
        title,
        "linear",
        path_name,
        controllers=(ControllerSpec("zd", 10.0), ControllerSpec("gd", 10.0, 1e-5)),
        claim=claim,
        reasons=_LINEAR_REASONS,
    )


def _nonlinear(key, title, path_name, controllers, claim, **kw) -> FigureScenario:
    reasons = dict(_NONLINEAR_REASONS)
    if any(c.kind == "zgd" for c in controllers):
        reasons |= _ZGD_REASONS
    return _figure(
        key,
        title,
        "nonlinear",
        path_name,
        controllers=controllers,
        x0={"x1": 0.5},
        solver=SolverSettings(rtol=1e-8, atol=1e-10),
        claim=claim,
        reasons=reasons,
        **kw,
    )


_ZGD = ControllerSpec("zgd", 5.0, 10.0)

#: The paper's Figures 3-8.
SCENARIOS: dict[str, FigureScenario] = {
    "figure3": _linear(
        "figure3",
        "ZD and GD, linear output y1 = x1 + x3, path y1d,s1",
        "y1d,s1",
        "y1 tracks y1d,s1 after a short time; the maximal steady-state residual "
        "is about 1e-5; GD takes longer to converge and its error keeps "
        "changing around zero (Figures 3a-3f).",
    ),
    "figure4": replace(
        _linear(
            "figure4",
            "ZD with lambda = 5 and lambda = 10 from random initial states",
            "y1d,s1",
            "The convergence time decreases as the lambdas increase from 5 to 10 "
            "(Figures 4a, 4b; many initial states).",
        ),
        controllers=(ControllerSpec("zd", 5.0), ControllerSpec("zd", 10.0)),
        lambda_values=(5.0, 10.0),
        n_initial=24,
        seed=4,
        horizon=10.0,
        t_transient=5.0,
        reasons={
            **_LINEAR_REASONS,
            "lambdas": "lambda = 5 and 10 for all four orders, as in the paper.",
            "x0": "24 initial states drawn with numpy default_rng(seed=4): "
            "x1 ~ U(0, pi/2) rad (the 'narrow space' of Section 5.1.1), "
            "x3 ~ U(-0.1, 0.1) rad, x2, x4 ~ U(-1, 1) rad/s.",
            "horizon": "10 s: every run has converged by then.",
            "t_transient": "5 s: every run from these initial states is "
            "within 1e-3 rad by 3.1 s (lambda = 5).",
        },
    ),
    "figure5": _linear(
        "figure5",
        "ZD and GD, linear output y1 = x1 + x3, path y1d,s2",
        "y1d,s2",
        "y1 tracks y1d,s2 after a short time; the maximal steady-state residual "
        "is about 1e-5; ZD outperforms GD (Figures 5a-5e).",
    ),
    "figure6": _nonlinear(
        "figure6",
        "ZD, nonlinear output y2 = x1^2 + x3^2, path y2d,s1",
        "y2d,s1",
        (ControllerSpec("zd", 5.0),),
        "The ZD controller cannot solve the tracking problem because of the DBZ "
        "problem (Figures 6a, 6b).",
    ),
    "figure7": _nonlinear(
        "figure7",
        "ZGD, nonlinear output y2 = x1^2 + x3^2, path y2d,s1",
        "y2d,s1",
        (_ZGD,),
        "y2 tracks y2d,s1 after a short time; the maximal steady-state residual "
        "is about 1e-4 (Figures 7a-7d).",
        eta_sweep=(0.01, 0.1, 1.0, 10.0, 100.0),
    ),
    "figure8": _nonlinear(
        "figure8",
        "ZGD, nonlinear output y2 = x1^2 + x3^2, path y2d,s2",
        "y2d,s2",
        (_ZGD,),
        "y2 tracks y2d,s2 after a short time; the maximal steady-state residual "
        "is about 1e-4 (Figures 8a-8d).",
        eta_sweep=(0.01, 0.1, 1.0, 10.0, 100.0),
    ),
}


def feasible_variant(scenario: FigureScenario) -> FigureScenario:
    """The feasible variant of a y2 scenario (not in the paper).

    Parameters
    ----------
    scenario : FigureScenario
        ``SCENARIOS["figure7"]`` or ``SCENARIOS["figure8"]``.

    Returns
    -------
    FigureScenario
        The same controller, initial state and horizon on the path
        ``VARIANT_OFFSET + VARIANT_SCALE * y2d``.

    Examples
    --------
    >>> feasible_variant(SCENARIOS["figure8"]).path
    '0.5 + 0.25*(sin(0.5*t)*exp(-t/5))'
    """
    return replace(
        scenario,
        key=scenario.key + "-variant",
        title=scenario.title + " -- feasible variant (not in the paper)",
        path_name=f"{VARIANT_OFFSET} + {VARIANT_SCALE} {scenario.path_name}",
        path=_variant(scenario.path_name),
        claim="(not in the paper) Theorem 3: limsup |e| <= R_m J_h gamma beta / "
        "(2 eta K_m K_g alpha lambda1 lambda2), corrected factor.",
        in_paper=False,
        eta_sweep=(),
    )
