r"""Discrete-time (sampled) versions of the ZD, ZGD and GD controllers.

:func:`sampled` turns a continuous controller into a python-control
discrete-time block (``dt = T``; the update function returns the next state)
whose output is held by a zero-order hold (ZOH) between samples.

Three rules, one per ``method``; they differ in the value held over
``[t_k, t_k + T)``. Write ``v_k`` for the continuous controller's output at
the sample (the ZD law ``u*(x_k, yd_k)``, or the ZGD/GD state ``u_k``). While
the input is held, the ZD error equation becomes
``e^{(r)} + c_1 e^{(r-1)} + ... + c_r e = a(x) (u_k - u*(x(t), t))``: the
tracking error is driven by the hold's deviation from the continuous law,
and, because the error filter is much slower than the sampling, by that
deviation's mean over each interval. The best constant to hold is the
interval mean of ``u*``; the rules estimate it from the multi-instant values
``v_k, v_{k-1}, v_{k-2}``:

- ``"zoh"`` (emulation): hold ``v_k``. The mean deviation is
  ``(T/2) du*/dt + O(T^2)``, so the steady-state tracking error is **O(T)**.
- ``"euler"``: Euler-type discrete ZD. The law's time derivative is estimated
  by the Euler-type (backward) difference ``(v_k - v_{k-1})/T`` (error O(T))
  and the first-order Taylor expansion of ``u*`` is averaged over the hold:
  ``v_k + (T/2)(v_k - v_{k-1})/T = (3 v_k - v_{k-1})/2``. The mean deviation
  is O(T^2): the tracking error is **O(T^2)**.
- ``"taylor"``: Taylor-type discrete ZD. The first and second derivatives come
  from the three-instant formulas ``(3 v_k - 4 v_{k-1} + v_{k-2})/(2T)`` and
  ``(v_k - 2 v_{k-1} + v_{k-2})/T^2`` (errors O(T^2) and O(T)), and the
  second-order Taylor expansion averaged over the hold gives
  ``v_k + (T/2) v' + (T^2/6) v'' = (23 v_k - 16 v_{k-1} + 5 v_{k-2})/12``.
  The mean deviation is O(T^3): the tracking error is **O(T^3)**.

The weights are those of the Adams-Bashforth formulas of orders 1, 2, 3, as
they must be: both integrate the polynomial through past samples over the
next interval. The Euler-type and Taylor-type names and the multi-instant
difference formulas follow the discrete-time zeroing-dynamics literature:
Y. Zhang, L. Jin, D. Guo, Y. Yin, Y. Chou, "Taylor-type 1-step-ahead
numerical differentiation rule for first-order derivative approximation and
ZNN discretization", J. Comput. Appl. Math. 273 (2015) 29-40; D. Guo,
Y. Zhang, "Zhang neural network, Getz-Marsden dynamic system, and
discrete-time algorithms for time-varying matrix inversion with application
to robots' kinematic control", Neurocomputing 97 (2012) 22-32. There, the
formulas discretize the ZD model of a time-varying equation (the solution
``u*(t)`` of ``a(x) u + J(x, t) = 0``, eq. 15 of the paper, here); here they
extrapolate the same solution over the hold, since a ZOH plant needs its
mean, not its value at a point. The first samples use the lower-order rules
until two past values exist.

For the flexible joint with ``y1 = x1 + x3`` (relative degree 4,
``a = K_s K_m K_g/(R_m J_h J_l)`` constant) the derivation is exact as
stated: ``e`` obeys the fourth-order ZD error filter driven by
``a (u_k - u*(t))``; its DC gain ``a / c_4`` (``c_4 = lambda^4``) maps the
mean deviation to the steady-state error, e.g. ``e ~ -a T du*/dt /
(2 lambda^4)`` for ``"zoh"``. The orders are measured in
``tests/test_sampled.py`` and ``docs/digital.md``.

The controller's own state (``u`` of ZGD and GD) is integrated from sample to
sample with ``x`` and ``yd`` frozen at the sample: when its law is affine in
that state, ``du/dt = alpha u + beta`` (ZGD and GD: ``alpha = -eta a^2``),
exactly (exponential Euler, ``u_{k+1} = u_k + T phi_1(alpha T)
(alpha u_k + beta)`` with ``phi_1(z) = (e^z - 1)/z``), which stays stable
for any ``eta T``; otherwise by forward Euler.
"""

from __future__ import annotations

import math
from typing import Literal

import control as ct
import numpy as np
import sympy as sp

from ..exceptions import ArgumentTypeError, SingularityError
from ..validation import check_choice, check_real
from .access import ControllerLaw, controller_law

__all__ = ["METHODS", "SampledController", "hold_weights", "sampled"]

#: The sampling rules of :func:`sampled`, with the order of their
#: steady-state tracking error in ``T``.
METHODS: dict[str, int] = {"zoh": 1, "euler": 2, "taylor": 3}

_WEIGHTS = {
    1: (1.0,),
    2: (1.5, -0.5),
    3: (23.0 / 12.0, -16.0 / 12.0, 5.0 / 12.0),
}


def hold_weights(order: int) -> tuple[float, ...]:
    """Weights of ``v_k, v_{k-1}, ...`` in the held value of a given order.

    Parameters
    ----------
    order : {1, 2, 3}
        1 for ``"zoh"``, 2 for ``"euler"``, 3 for ``"taylor"``.

    Returns
    -------
    tuple of float
        They sum to 1 (a constant law is held unchanged).

    Examples
    --------
    >>> hold_weights(3)
    (1.9166666666666667, -1.3333333333333333, 0.4166666666666667)
    >>> sum(hold_weights(2))
    1.0
    """
    return _WEIGHTS[order]


def _phi1(z: float) -> float:
    return 1.0 if z == 0.0 else math.expm1(z) / z


def _lambdify(args, expr):
    return sp.lambdify(args, expr, modules="math", cse=True)


class SampledController(ct.NonlinearIOSystem):
    """A sampled controller: a python-control discrete-time block.

    Build it with :func:`sampled`. Its state is the controller's own state
    (``u`` for ZGD/GD), the past outputs the hold rule needs (``u[k-1]``,
    ``u[k-2]``) and a sample counter (``count``, which starts the rule with
    the lower orders); its output ``u`` is the value held until the next
    sample.

    Parameters
    ----------
    law : ControllerLaw
        The continuous law (from :func:`~zdcontrol.digital.access.controller_law`).
    dt : float
        Sample period ``T``.
    method : {"zoh", "euler", "taylor"}
        The hold rule.
    name : str
        Block name.

    Attributes
    ----------
    law : ControllerLaw
    method : str
    order : int
        Predicted order of the steady-state tracking error in ``T``.
    x0 : dict
        Default initial state.
    """

    def __init__(self, law: ControllerLaw, dt: float, method: str, name: str):
        self.law = law
        self.method = method
        self.order = METHODS[method]
        self.period = dt
        inputs = [*law.states, *law.references]
        own = law.own_state
        nv = len(inputs)
        vec = sp.IndexedBase("_v", shape=(nv,))
        sub = {s: vec[i] for i, s in enumerate(inputs)}
        z = sp.Symbol("_z", real=True)
        if own is not None:
            sub[own] = z
        numeric = law.numeric(law.law).xreplace(sub)
        self._dynamic = own is not None
        if self._dynamic:
            alpha = sp.diff(numeric, z)
            self._affine = sp.diff(alpha, z) == 0
            self._dyn = _lambdify((vec, z), numeric)
            self._alpha = _lambdify((vec, z), alpha)
            self._out = None
        else:
            self._out = _lambdify((vec, z), numeric)
            self._a = _lambdify((vec,), law.numeric(law.decoupling).xreplace(sub))
        self._nhist = self.order - 1
        states = (["u"] if self._dynamic else []) + [
            f"u[k-{j}]" for j in range(1, self.order)
        ]
        if self.order > 1:
            states.append("count")
        self.x0 = {"u": law.u0} if self._dynamic else {}
        super().__init__(
            self._update,
            self._output,
            inputs=law.input_names,
            outputs=["u"],
            states=states,
            dt=dt,
            name=name,
        )

    def initial_vector(self) -> np.ndarray:
        """The default initial state as an array (see :attr:`x0`).

        Returns
        -------
        numpy.ndarray
        """
        x = np.zeros(self.nstates)
        if self._dynamic:
            x[0] = self.law.u0
        return x

    def _raw(self, t, z, v):
        """The continuous controller's output ``v_k`` at the sample."""
        if self._dynamic:
            return z
        a = self._a(v)
        tol = self.law.tol
        if tol is not None and not abs(a) >= tol:
            nx = len(self.law.states)
            raise SingularityError(
                f"{self.name}: L_G L_f^{self.law.degree - 1} h = {a:.3e} fell below "
                f"the tolerance {tol:g} at the sample t = {t:.6g} (x = "
                f"{np.array2string(np.asarray(v[:nx]), precision=6)}); the ZD law "
                "divides by it. Use a ZGD controller, or start away from the "
                "singular set.",
                t=t,
                x=np.asarray(v[:nx]),
                tol=tol,
                value=a,
            )
        return self._out(v, 0.0)

    def step(self, t: float, state, inputs) -> tuple[float, np.ndarray]:
        """One sample: the held output and the next state.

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
            If a ZD law's divisor is below its tolerance at the sample.
        """
        state = np.asarray(state, dtype=float)
        v = np.asarray(inputs, dtype=float)
        z = float(state[0]) if self._dynamic else 0.0
        raw = self._raw(t, z, v)
        off = 1 if self._dynamic else 0
        hist = state[off : off + self._nhist]
        if self._nhist:
            count = int(state[-1])
            weights = _WEIGHTS[min(count, self._nhist) + 1]
            u = weights[0] * raw + sum(
                w * h for w, h in zip(weights[1:], hist, strict=False)
            )
        else:
            u = raw
        nxt = np.empty_like(state)
        if self._dynamic:
            g = self._dyn(v, z)
            if self._affine:
                nxt[0] = z + self.period * _phi1(self._alpha(v, z) * self.period) * g
            else:
                nxt[0] = z + self.period * g
        if self._nhist:
            nxt[off] = raw
            nxt[off + 1 : off + self._nhist] = hist[: self._nhist - 1]
            nxt[-1] = min(count + 1, self._nhist)
        return float(u), nxt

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

    See the module documentation for the three rules and their orders.

    Parameters
    ----------
    controller : ControllerBlock
        A continuous controller from :func:`~zdcontrol.zd_controller`,
        :func:`~zdcontrol.zgd_controller` or :func:`~zdcontrol.gd_controller`.
    dt : float
        Sample period ``T`` (s), > 0.
    method : {"zoh", "euler", "taylor"}, default "zoh"
        ``"zoh"`` holds the law's value at the sample (O(T) tracking
        error); ``"euler"`` (Euler-type, O(T^2)) and ``"taylor"``
        (Taylor-type, O(T^3)) hold multi-instant estimates of the law's mean
        over the hold.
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
        If ``controller`` is not a zdcontrol controller, ``dt`` is not a real
        number or ``method`` is not a string.
    ArgumentError
        If ``dt`` is not finite and > 0, or ``method`` is unknown.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> from zdcontrol.digital import sampled
    >>> plant = zd.plants.flexible_joint()
    >>> block = sampled(zd.zd_controller(plant, 10), 1e-3, method="taylor")
    >>> block.dt, block.order, block.state_labels
    (0.001, 3, ['u[k-1]', 'u[k-2]', 'count'])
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
    method = check_choice(method, "method", METHODS)
    if name is not None and not isinstance(name, str):
        raise ArgumentTypeError(f"name must be a string, got {type(name).__name__}")
    return SampledController(law, period, method, name or law.name)
