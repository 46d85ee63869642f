"""Discrete-time (sampled) versions of the ZD, ZGD and GD controllers.

:func:`sampled` turns a continuous controller into a python-control
discrete-time block (``dt = T``; the update function returns the next state)
whose output is held by a zero-order hold (ZOH) between samples.

**Static laws (ZD).** While the input is held at ``w`` over
``[t_k, t_k + T)``, the ZD error equation becomes ``e^{(r)} + c_1
e^{(r-1)} + ... + c_r e = a(x) delta(t)``, ``delta = w - u*(x(t), t)``: the
tracking error is the hold's deviation from the continuous law ``u*`` along
the trajectory, filtered by ``g``, the impulse response of
``1/(s^r + c_1 s^{r-1} + ... + c_r)``. Expanding ``g`` over each interval
(midpoint ``m``) and summing, with ``D1`` the slope of ``u*`` inside an
interval (``delta ~ mean - D1 (s - m)``, so ``int (s - m) delta = -D1
T^3/12``) and ``g(0) = 0`` (``r >= 2``), the filter being much slower than
the sampling::

    e ~ (a / c_r) [ mean(delta) + (T^2 / 12) dD1/dt ] + O(T^3)

(``dD1/dt`` is the slow, sample-to-sample change of the slope). Three rules:

- ``"zoh"`` (emulation): ``w = u*(x_k, yd_k)``. ``mean(delta) = -(T/2) D1 +
  O(T^2)``: the steady-state error is **O(T)**, about ``a T |du*/dt| / (2
  lambda^4)`` for the flexible joint with all ``lambda_i = lambda``.
- ``"euler"`` (Euler-type discrete ZD): the first-order Taylor expansion of
  ``u*`` along the model over the hold, averaged,
  ``w = u*_k + (T/2) D1(w)``, where ``D1 = du*/dt = L_{f + G w} u* + sum_j
  (d u*/d yd_j) yd_{j+1}`` is derived symbolically (Lie derivative along the
  plant under the held ``w`` and along the reference chain). ``D1`` is affine
  in ``w``, so ``w = (u*_k + (T/2) D1|_{w=0}) / (1 - (T/2) dD1/dw)``. The law
  receives ``yd_0 .. yd_r`` only; the one derivative more it needs,
  ``yd_{r+1}``, comes from the Euler-type (backward) difference
  ``(yd_r[k] - yd_r[k-1]) / T`` (error O(T)). ``mean(delta) = -(T^2/6) D2 +
  O(T^2)`` with ``D2`` the curvature of ``u*`` inside the interval: the
  tracking error is **O(T^2)**.
- ``"taylor"`` (Taylor-type discrete ZD): the second-order expansion plus the
  first-moment term, ``w = u*_k + (T/2) D1(w) + (T^2/6) D2 - (T/12) (D1_k(w)
  - D1_{k-1})``, with ``D2 = d^2 u*/dt^2`` derived the same way and
  evaluated at the previously held value (the difference is O(T), times
  ``T^2``), and ``D1_{k-1}`` the slope of the previous interval;
  ``yd_{r+1}`` and ``yd_{r+2}`` come from the three-instant formulas
  ``(3 yd_r[k] - 4 yd_r[k-1] + yd_r[k-2]) / (2T)`` (error O(T^2)) and
  ``(yd_r[k] - 2 yd_r[k-1] + yd_r[k-2]) / T^2`` (error O(T)). Both terms of
  the error formula are then O(T^3): the tracking error is **O(T^3)**.
  Without the first-moment term the measured slope is 2.2 (the mean
  deviation is O(T^3), measured, but ``(T^2/12) dD1/dt`` remains).

Why the model and not only past samples: along the hybrid trajectory
``u*(x(t), t)`` has a kink at every sample (``du*/dt`` jumps by
``(L_G u*) (w_k - w_{k-1}) = O(T)`` when the held input changes), so a
polynomial extrapolation of past values of ``u*`` alone (Adams-Bashforth
weights) is limited to O(T^2) whatever its order; measured on the flexible
joint, its three-instant version gave slope 2.0, not 3.

The Euler-type and Taylor-type names and the multi-instant difference
formulas follow the discrete-time zeroing-dynamics (ZD/ZNN) literature, where
they discretize the ZD model of a time-varying problem, e.g. the Taylor-type
formula ``xdot_k ~ (2 x_{k+1} - 3 x_k + 2 x_{k-1} - x_{k-2}) / (2 tau)`` with
O(tau^2) error: Y. Zhang, L. Jin, D. Guo, Y. Yin, Y. Chou, "Taylor-type
1-step-ahead numerical differentiation rule for first-order derivative
approximation and ZNN discretization", J. Comput. Appl. Math. 273 (2015)
29-40; D. Guo, Y. Zhang, "Zhang neural network, Getz-Marsden dynamic
system, and discrete-time algorithms for time-varying matrix inversion with
application to robots' kinematic control", Neurocomputing 97 (2012) 22-32.
Here the time-varying problem is ``a(x) u + J(x, t) = 0`` (eq. 15 of the
paper), whose solution ``u*`` is held by the ZOH, and the backward
(present and past instants only) versions of the formulas supply the
reference derivatives the expansion needs. The first samples use the
lower-order differences until enough past values exist.

For the flexible joint with ``y1 = x1 + x3`` (relative degree 4,
``a = K_s K_m K_g/(R_m J_h J_l)`` constant, ``u* = -J/a``) the derivation
holds as stated; the measured orders are in ``docs/digital.md`` and are
tested in ``tests/test_sampled.py``.

**Dynamic laws (ZGD, GD).** The controller's state ``u`` is the output; it
is integrated from sample to sample with ``x`` and ``yd`` frozen at the
sample. ``"zoh"``: exactly for the frozen coefficients when the law is
affine in ``u``, ``du/dt = alpha u + beta`` (ZGD and GD: ``alpha = -eta
a^2``): ``u_{k+1} = u_k + T phi_1(alpha T) (alpha u_k + beta)``,
``phi_1(z) = (e^z - 1)/z`` (exponential Euler, stable for any ``eta T``; a
law not affine in ``u`` falls back to forward Euler). ``"euler"``: forward
Euler ``u_{k+1} = u_k + T du/dt``, stable only for ``|alpha| T < 2``.
``"taylor"`` is a design for static laws and is refused.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import control as ct
import numpy as np
import sympy as sp

from ..base.outcome import guard_holds, nonfinite_error, singularity_error
from ..base.validation import check_choice, check_real
from ..exceptions import ArgumentError, ArgumentTypeError
from ..symbolic.iosys import TIME, Guard
from ..symbolic.names import lambdify
from .law import ControllerLaw, controller_law

__all__ = ["METHODS", "SampledController", "hold_expressions", "sampled"]

#: The rules of :func:`sampled` and the order in ``T`` of the steady-state
#: tracking error of a static (ZD) law under each.
METHODS: dict[str, int] = {"zoh": 1, "euler": 2, "taylor": 3}


def _phi1(z: float) -> float:
    return 1.0 if z == 0.0 else math.expm1(z) / z


def hold_expressions(law: ControllerLaw, second: bool = True) -> dict[str, sp.Expr]:
    """The symbolic pieces of the Euler-/Taylor-type holds of a static law.

    With ``w`` the held value, ``psi1``, ``psi2`` standing for
    ``yd_{r+1}``, ``yd_{r+2}`` and the Lie derivative ``L`` along
    ``(f + G w, yd_1, .., yd_r, psi1)`` (and ``psi1' = psi2``):
    ``D1 = L u*`` split as ``D1_0 + D1_1 w``, and ``D2 = L D1``. Parameters
    stay symbolic.

    Parameters
    ----------
    law : ControllerLaw
        A static law (no own state).
    second : bool, default True
        Also derive ``D2`` (the Taylor-type rule needs it).

    Returns
    -------
    dict
        ``"u"``: ``u*``; ``"D1_0"``, ``"D1_1"``, ``"D2"`` (in ``w``);
        ``"w"``, ``"psi1"``, ``"psi2"``: the symbols.

    Examples
    --------
    A double integrator ``x1' = x2, x2' = u`` with ``y = x1`` and both
    lambdas 1: ``u* = yd2 + 2 (yd1 - x2) + (yd0 - x1)``, so ``du*/dt =
    psi1 + 2 (yd2 - w) + (yd1 - x2)``:

    >>> import zdcontrol as zd
    >>> from zdcontrol.blocks.law import controller_law
    >>> plant = zd.AffineSystem(["x1", "x2"], ["x2", 0], [0, 1], "x1")
    >>> pieces = hold_expressions(controller_law(zd.zd_controller(plant, 1)))
    >>> sp.nsimplify(sp.expand(pieces["D1_0"])), float(pieces["D1_1"])
    (_psi1 - x2 + yd1 + 2*yd2, -2.0)
    """
    system = law.system
    w, psi1, psi2 = sp.symbols("_w _psi1 _psi2", real=True)
    flow = list(system.f + system.G[:, 0] * w)
    refs = law.references
    chain = [*refs[1:], psi1]

    def lie(expr):
        out = sum(
            sp.diff(expr, xi) * fi for xi, fi in zip(law.states, flow, strict=True)
        )
        out += sum(sp.diff(expr, yj) * gj for yj, gj in zip(refs, chain, strict=True))
        return out + sp.diff(expr, psi1) * psi2

    ustar = law.law
    d1 = lie(ustar)
    d1_1 = sp.diff(d1, w)
    d1_0 = d1.xreplace({w: 0})
    pieces = {"u": ustar, "D1_0": d1_0, "D1_1": d1_1, "w": w, "psi1": psi1}
    if second:
        pieces |= {"D2": lie(d1_0 + d1_1 * w), "psi2": psi2}
    return pieces


class SampledController(ct.NonlinearIOSystem):
    """A sampled controller: a python-control discrete-time block.

    Build it with :func:`sampled`. Its output ``u`` is the value held until
    the next sample. Its state: for a dynamic law (ZGD/GD) the controller's
    ``u``; for a static law under ``"euler"``/``"taylor"`` the past values of
    ``yd[r]`` the difference formulas need, the last held value and slope
    (``"taylor"``) and a sample counter (``count``, which starts the
    formulas with the lower orders).

    Parameters
    ----------
    law : ControllerLaw
        The continuous law (from
        :func:`~zdcontrol.blocks.law.controller_law`).
    dt : float
        Sample period ``T``.
    method : {"zoh", "euler", "taylor"}
        The rule (see :mod:`zdcontrol.blocks.sampled`).
    name : str
        Block name.
    guards : sequence of Guard, optional
        The continuous block's guards (numeric, in its inputs), checked at
        every sample with the same condition as in the continuous loop
        (``|divisor| >= tol`` and ``|numerator / divisor| <= max_ratio``:
        ``umax`` for a ZD law); default: the law's tolerance on its
        decoupling term.

    Attributes
    ----------
    law : ControllerLaw
    method : str
    period : float
        ``T``.
    order : int or None
        Predicted order in ``T`` of the steady-state tracking error (static
        laws), else None.
    dynamic : bool
        Whether the law has its own state (ZGD/GD).
    affine_in_state : bool
        (Dynamic laws) whether ``du/dt`` is affine in ``u``, so that
        ``"zoh"`` integrates it exactly for frozen coefficients.
    expressions : dict
        The symbolic pieces the step evaluates (parameters symbolic):
        :func:`hold_expressions` for a static law, ``{"g": du/dt,
        "alpha": d(du/dt)/du}`` for a dynamic one.
    x0 : dict
        Default initial state.
    """

    def __init__(
        self,
        law: ControllerLaw,
        dt: float,
        method: str,
        name: str,
        guards: Sequence[Guard] | None = None,
    ):
        self.law = law
        self.method = method
        self.period = dt
        self.dynamic = law.own_state is not None
        if self.dynamic and method == "taylor":
            raise ArgumentError(
                f"method 'taylor' is a design for static (ZD) laws; controller "
                f"{law.name} ({law.kind}) has its own state: use 'zoh' (exact for "
                "the frozen coefficients) or 'euler'"
            )
        inputs = [*law.states, *law.references]
        vec = sp.IndexedBase("_v", shape=(len(inputs),))
        sub = {sym: vec[i] for i, sym in enumerate(inputs)}
        self.guards = self._guards(law, guards)
        self._guardfun = self._guard_function(vec, sub)
        if self.dynamic:
            g = law.law
            self.expressions = {"g": g, "alpha": sp.diff(g, law.own_state)}
            self.affine_in_state = (
                sp.diff(self.expressions["alpha"], law.own_state) == 0
            )
            z = sp.Symbol("_z", real=True)
            sub[law.own_state] = z
            num = [
                law.numeric(self.expressions[k]).xreplace(sub) for k in ("g", "alpha")
            ]
            self._gfun = lambdify((vec, z), num, "math", cse=True)
            self.order = None
            states = ["u"]
            self.x0 = {"u": law.u0}
        else:
            w, psi1, psi2 = sp.symbols("_w _psi1 _psi2", real=True)
            if method == "zoh":
                pieces = {"u": law.law}
            else:
                pieces = hold_expressions(law, second=method == "taylor")
            self.expressions = pieces
            self.order = METHODS[method]
            zero = sp.S.Zero
            num = [
                law.numeric(pieces.get(k, zero)).xreplace(sub)
                for k in ("u", "D1_0", "D1_1", "D2")
            ]
            self._hold = lambdify((vec, psi1, psi2, w), num, "math", cse=True)
            ydr = f"yd[{law.degree}]"
            states = {
                "zoh": [],
                "euler": [f"{ydr}[k-1]", "count"],
                "taylor": [f"{ydr}[k-1]", f"{ydr}[k-2]", "u[k-1]", "D1[k-1]", "count"],
            }[method]
            self.x0 = {}
            self.affine_in_state = False
        super().__init__(
            self._update,
            self._output,
            inputs=law.input_names,
            outputs=["u"],
            states=states,
            dt=dt,
            name=name,
        )

    @staticmethod
    def _guards(law: ControllerLaw, guards) -> tuple:
        if guards is not None:
            return tuple(guards)
        if law.tol is None:
            return ()
        description = f"L_G L_f^{law.degree - 1} h"
        return (Guard(law.numeric(law.decoupling), law.tol, description),)

    def _guard_function(self, vec, sub):
        if not self.guards:
            return None
        z = sp.Symbol("_z", real=True)
        sub = dict(sub)
        if self.law.own_state is not None:
            sub[self.law.own_state] = z
        exprs = [e.xreplace(sub) for g in self.guards for e in (g.expr, g.numerator)]
        return lambdify((TIME, vec, z), exprs, "math", cse=True)

    def __reduce__(self):
        # the lambdified functions do not pickle; the law they come from does
        return (
            type(self),
            (self.law, self.period, self.method, self.name, self.guards),
        )

    def _check_guards(self, t: float, v: np.ndarray, z: float) -> None:
        """Raise the guard that trips at this sample (``umax`` included)."""
        if self._guardfun is None:
            return
        nx = len(self.law.states)
        try:
            values = self._guardfun(t, v, z)
        except (ArithmeticError, ValueError):
            values = [math.nan] * (2 * len(self.guards))
        for i, g in enumerate(self.guards):
            value, num = float(values[2 * i]), float(values[2 * i + 1])
            if not (math.isfinite(value) and math.isfinite(num)):
                raise nonfinite_error(
                    self.name, f"guard value {g.description}", t, v[:nx]
                )
            if not guard_holds(value, num, g.tol, g.max_ratio):
                raise singularity_error(
                    self.name,
                    g.description,
                    g.tol,
                    g.max_ratio,
                    t,
                    v[:nx],
                    value,
                    advice=g.advice,
                    numerator=num,
                )

    def initial_vector(self) -> np.ndarray:
        """The default initial state as an array (see :attr:`x0`).

        Returns
        -------
        numpy.ndarray
        """
        x = np.zeros(self.nstates)
        if self.dynamic:
            x[0] = self.law.u0
        return x

    def step(self, t: float, state, inputs) -> tuple[float, np.ndarray]:
        """One sample: the value to hold and the next state.

        Parameters
        ----------
        t : float
            Sample time.
        state : array_like
            The block's state (see :attr:`state_labels`).
        inputs : array_like
            Plant states, then ``yd[0] .. yd[r]``.

        Returns
        -------
        u : float
            The value to hold until the next sample.
        next_state : numpy.ndarray

        Raises
        ------
        SingularityError
            If a guard of the law trips at the sample (its divisor below the
            tolerance, or the command beyond ``umax``).
        SimulationError
            If a guard's value is not finite there.
        """
        state = np.array(state, dtype=float)
        v = np.asarray(inputs, dtype=float)
        T = self.period
        if self.dynamic:
            z = float(state[0])
            self._check_guards(t, v, z)
            g, alpha = self._gfun(v, z)
            rate = (
                _phi1(alpha * T)
                if (self.method == "zoh" and self.affine_in_state)
                else 1.0
            )
            return z, np.array([z + T * rate * g])
        ydr = float(v[-1])
        method = self.method
        count = int(state[-1]) if method != "zoh" else 0
        psi1 = psi2 = 0.0
        if method == "euler" and count >= 1:
            psi1 = (ydr - state[0]) / T
        elif method == "taylor" and count >= 2:
            psi1 = (3.0 * ydr - 4.0 * state[0] + state[1]) / (2.0 * T)
            psi2 = (ydr - 2.0 * state[0] + state[1]) / T**2
        elif method == "taylor" and count == 1:
            psi1 = (ydr - state[0]) / T
        self._check_guards(t, v, 0.0)
        ustar, d10, d11, _ = self._hold(v, psi1, psi2, 0.0)
        if method == "zoh":
            return float(ustar), state
        if method == "euler":
            w = (ustar + 0.5 * T * d10) / (1.0 - 0.5 * T * d11)
            return float(w), np.array([ydr, min(count + 1, 1)])
        previous = state[2] if count >= 1 else ustar
        d2 = self._hold(v, psi1, psi2, previous)[3]
        # first-moment correction -(T/12) (D1_k - D1_{k-1}), D1_k = d10 + d11 w
        d1_prev = state[3] if count >= 1 else None
        num = ustar + 0.5 * T * d10 + T**2 / 6.0 * d2
        den = 1.0 - 0.5 * T * d11
        if d1_prev is not None:
            num -= T / 12.0 * (d10 - d1_prev)
            den += T / 12.0 * d11
        w = num / den
        return float(w), np.array([ydr, state[0], w, d10 + d11 * w, min(count + 1, 2)])

    def _update(self, t, x, u, params=None):
        return self.step(t, x, u)[1]

    def _output(self, t, x, u, params=None):
        return np.array([self.step(t, x, u)[0]])


def sampled(
    controller,
    dt: float,
    method: Literal["zoh", "euler", "taylor"] = "zoh",
    name: str | None = None,
) -> SampledController:
    """A discrete-time version of a ZD, ZGD or GD controller.

    See :mod:`zdcontrol.blocks.sampled` for the rules, their derivation and
    their orders.

    Parameters
    ----------
    controller : ControllerBlock
        A continuous controller from :func:`~zdcontrol.zd_controller`,
        :func:`~zdcontrol.zgd_controller` or :func:`~zdcontrol.gd_controller`.
    dt : float
        Sample period ``T`` (s), > 0.
    method : {"zoh", "euler", "taylor"}, default "zoh"
        ZD: ``"zoh"`` holds the law's value at the sample (O(T) tracking
        error), ``"euler"`` (Euler-type, O(T^2)) and ``"taylor"``
        (Taylor-type, O(T^3)) hold the law's Taylor expansion along the
        model averaged over the hold. ZGD/GD: ``"zoh"`` integrates the
        controller's state exactly for the frozen coefficients, ``"euler"``
        by forward Euler.
    name : str, optional
        Block name (default: the controller's).

    Returns
    -------
    SampledController
        A :class:`control.NonlinearIOSystem` with ``dt = T``, the
        controller's inputs (plant states, ``yd[0] .. yd[r]``) and output
        ``u``.

    Raises
    ------
    ArgumentTypeError
        If ``controller`` is not a continuous zdcontrol controller, ``dt``
        is not a real number or ``method`` not a string.
    ArgumentError
        If ``dt`` is not finite and > 0, ``method`` is unknown, or
        ``"taylor"`` is asked for a dynamic law.

    See Also
    --------
    simulate_sampled : The sampled-data loop.
    export_c : The law as C code.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> from zdcontrol.digital import sampled
    >>> plant = zd.plants.flexible_joint()
    >>> block = sampled(zd.zd_controller(plant, 10), 1e-3, method="taylor")
    >>> block.dt, block.order, block.state_labels
    (0.001, 3, ['yd[4][k-1]', 'yd[4][k-2]', 'u[k-1]', 'D1[k-1]', 'count'])
    >>> block.isdtime(strict=True)
    True
    """
    if isinstance(controller, SampledController):
        raise ArgumentTypeError(
            f"controller {controller.name} is already sampled (dt = "
            f"{controller.dt}); pass the continuous controller to sampled()"
        )
    law = controller_law(controller)
    period = check_real(dt, "dt", low=0.0, low_open=True)
    rule = check_choice(method, "method", METHODS)
    if name is not None and not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a string, got {type(name).__name__}")
    return SampledController(law, period, rule, name or law.name, controller.guards)
