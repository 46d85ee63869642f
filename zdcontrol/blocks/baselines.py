"""Linear baselines designed on the linearized plant: LQR and PID.

Researchers compare the ZD family with what they would use otherwise: a
controller designed on the linearization of the plant at an operating point
and run on the nonlinear plant, for one output or several. Everything here
goes through python-control: :func:`control.find_operating_point`,
:func:`control.linearize`, :func:`control.lqr`,
:func:`control.create_statefbk_iosystem`. The exact symbolic Jacobian of the
model is used to detect an output whose gradient vanishes at the operating
point (finite differences would return a tiny, meaningless gradient there).

The controllers plug into :func:`~zdcontrol.closed_loop`: the LQR tracker
reads the plant states and the reference signals, the PID the errors
(``e = y - yd[0]``); both output the plant's input names. The PID family
is :mod:`zdcontrol.blocks.pid`, the linearization
:mod:`zdcontrol.blocks.linearization`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import control as ct
import numpy as np
import sympy as sp

from ..base.validation import check_choice, check_real_array
from ..exceptions import DesignError
from ..model.base import is_model
from ..symbolic.iosys import SymbolicIOSystem
from ..symbolic.signals import reference_names, reference_symbols
from .block import check_name
from .linearization import (
    check_bool,
    check_equilibrium,
    check_outputs,
    linear_degrees,
    linearize,
    operating_point,
    point,
    system_jacobians,
)
from .loop import plant_block
from .pid import PIDDesign, decentralized_pid, pid_controller
from .reference_maps import _flat_map, _static_map, flat_reference_map

__all__ = [
    "LQRDesign",
    "PIDDesign",
    "decentralized_pid",
    "flat_reference_map",
    "linearize",
    "lqr_tracker",
    "mimo_lqr_tracker",
    "operating_point",
    "pid_controller",
]


def _default_q(C: np.ndarray, integral_action: bool) -> np.ndarray:
    p, n = C.shape
    Qx = 1e3 * C.T @ C + 1e-2 * np.eye(n)
    Qx = (Qx + Qx.T) / 2  # a BLAS product of a numeric C is symmetric to rounding
    if not integral_action:
        return Qx
    Q = np.zeros((n + p, n + p))
    Q[:n, :n] = Qx
    Q[n:, n:] = 1e5 * np.eye(p)
    return Q


def _check_weights(Q, R, nq: int, n: int, m: int, integral_action: bool) -> None:
    if Q.shape != (nq, nq):
        raise DesignError(
            f"Q must be {nq} x {nq} ({n} states"
            + (" + the integral states" if integral_action else "")
            + f"), got shape {Q.shape}"
        )
    _check_symmetric(Q, "Q")
    if np.min(np.linalg.eigvalsh(Q)) < -1e-12:
        raise DesignError(
            f"Q must be positive semidefinite, its smallest eigenvalue is "
            f"{np.min(np.linalg.eigvalsh(Q)):.3g}; raise its diagonal"
        )
    if R.shape == (m, m):
        _check_symmetric(R, "R")
    if R.shape != (m, m) or not np.min(np.linalg.eigvalsh(R)) > 0:
        what = "a positive scalar (1 x 1)" if m == 1 else f"{m} x {m} positive definite"
        raise DesignError(f"R must be {what}, got {R.tolist()}")


def _check_symmetric(W: np.ndarray, what: str) -> None:
    """Refuse a weight that python-control's ``lqr`` would not read as symmetric.

    ``control.lqr`` takes a weight as symmetric when ``W - W^T < eps``
    entrywise; the cost ``x^T W x`` reads only the symmetric part.
    """
    gap = float(np.max(np.abs(W - W.T)))
    if gap >= np.finfo(float).eps:
        raise DesignError(
            f"{what} must be symmetric, but its largest |{what} - {what}^T| is "
            f"{gap:.3g}: pass ({what} + {what}.T) / 2, which has the same cost "
            f"(the quadratic form reads only the symmetric part)"
        )


def _operating_inputs(system, xeq, ueq, params) -> tuple[np.ndarray, np.ndarray]:
    """``(x, u)``; without ``ueq``, the input that best holds ``x`` still."""
    x, u = point(system, xeq, ueq)
    if ueq is None:
        _, B, _ = system_jacobians(system, x, u, params)
        block = plant_block(system, params=params)
        drift = np.asarray(block.dynamics(0.0, x, u), dtype=float).reshape(-1)
        u = np.linalg.lstsq(B, -drift, rcond=None)[0]
    return x, u


def _feedforward(
    system, F, orders, x, u, params, xd, ud, name, design
) -> SymbolicIOSystem:
    """``[xd; ud] = [x; u] + F (yd - [y_eq, 0, ..])`` as a block on the paths.

    ``design``: the design's state names, its operating point (the tangent
    coordinates of a robot with continuous joints, else ``x``) and its
    output gradient ``C``. A wrapped output's reference value is taken
    modulo ``2 pi`` nearest the linear output ``y_lin = y_eq + C_i (x -
    x_eq)``: ``yd_i`` becomes ``y_lin - e_i`` with ``e_i`` the model's
    :meth:`~zdcontrol.model.base.Model.output_error`, so that ``C_i (x -
    x_ref)`` is that error and a path through ``+-pi`` is tracked the short
    way round; the block then reads the design's states too.
    """
    names, origin, C = design
    syms = reference_symbols(list(orders))
    flat = [s for group in syms for s in group]
    block = plant_block(system, params=params)
    y0 = np.asarray(block.output(0.0, x, u), dtype=float)[: system.noutputs]
    shift = [
        y0[i] if k == 0 else 0.0 for i, g in enumerate(syms) for k in range(len(g))
    ]
    read = list(flat)
    states = [sp.Symbol(n, real=True) for n in names]
    wrapped = [i for i, w in enumerate(system.wrapped_outputs) if w]
    for i in wrapped:
        linear = y0[i] + sum(
            (
                float(c) * (s - float(o))
                for c, s, o in zip(C[i], states, origin, strict=True)
                if c != 0
            ),
            sp.Integer(0),
        )
        read[flat.index(syms[i][0])] = linear - system.output_error(
            i, linear, syms[i][0]
        )
    refs = sp.Matrix(np.r_[origin, u]) + sp.Matrix(F) * (
        sp.Matrix(read) - sp.Matrix(shift)
    )
    references = [nm for g in reference_names(list(orders)) for nm in g]
    measured = states if wrapped else []
    return SymbolicIOSystem(
        states=[],
        inputs=[*measured, *flat],
        dynamics=[],
        outputs=list(refs),
        input_names=[*(s.name for s in measured), *references],
        output_names=[*xd, *ud],
        name=f"{name}_ff",
    )


@dataclass(frozen=True, eq=False)
class LQRDesign:
    """The design record of an LQR tracker (its ``design`` attribute).

    Built by :func:`lqr_tracker`. Each parameter is kept as the attribute of
    the same name.

    Parameters
    ----------
    K : numpy.ndarray
        The gain, shape ``(m, n)`` or ``(m, n + p)`` with the integral gains
        last.
    Q, R : numpy.ndarray
        The weights used.
    poles : numpy.ndarray
        Closed-loop eigenvalues of the linear design.
    integral_action : bool
        Whether the integrals of the output errors are states of the
        controller.
    feedforward : {"flat", "static", "none"}
        The reference map used (``"auto"`` resolved).
    reference_map : numpy.ndarray
        ``F`` with ``[dx_ref; du_ref] = F [dyd, yd', ..]`` (see
        :func:`flat_reference_map`; per output, in order, for several).
    linearization : control.StateSpace
        The linear model the design is made on: the model's exact Jacobians
        at the operating point, signals named as :func:`linearize` names
        them.
    xeq, ueq : numpy.ndarray
        The operating point.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> d = lqr_tracker(flexible_joint()).design
    >>> d.K.shape, d.feedforward, d.integral_action, bool(max(d.poles.real) < 0)
    ((1, 5), 'flat', True, True)
    """

    K: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    poles: np.ndarray
    integral_action: bool
    feedforward: str
    reference_map: np.ndarray
    linearization: ct.StateSpace
    xeq: np.ndarray
    ueq: np.ndarray


def lqr_tracker(
    system,
    Q=None,
    R=None,
    integral_action: bool = True,
    xeq=None,
    ueq=None,
    feedforward: Literal["auto", "flat", "static", "none"] = "auto",
    params: Mapping[str, float] | None = None,
    name: str = "lqr",
) -> ct.InterconnectedSystem:
    """An LQR tracking controller with integral action, designed on the linearization.

    The plant is linearized at ``(xeq, ueq)`` with the model's exact
    Jacobians (:meth:`AffineSystem.jacobians`); the gain comes from
    :func:`control.lqr` with the integrals of ``C (x - x_ref)`` as extra
    states (``C`` is the output gradient, so this is ``y - yd`` for a linear
    output such as ``x1 + x3``), and the controller is
    :func:`control.create_statefbk_iosystem`::

        u = u_ref - K (x - x_ref) - K_i z,    dz/dt = C (x - x_ref)

    The references ``x_ref, u_ref`` come from ``yd`` and its derivatives
    (see :func:`flat_reference_map`), in an inner :func:`control.interconnect`
    so that the result has the same inputs as a ZD controller. One output or
    several (one integral per output).

    A robot with continuous joints (:func:`~zdcontrol.plants.from_urdf`,
    ``nq > nv``) is designed in its tangent coordinates (``2 nv`` states:
    the joint angles and velocities, ``model.jacobians(...,
    coordinates="tangent")``): the controller reads the robot's states
    through the model's ``tangent_chart`` block (angles by Pinocchio's
    ``difference`` from the operating point), whose outputs ``t[k]`` are
    the states of ``design.linearization``.

    An output that wraps modulo ``2 pi`` (``model.wrapped_outputs``: a
    continuous joint's angle, or any model that says so) is compared with
    its reference through the model's ``output_error``: the reference
    value is taken modulo ``2 pi`` nearest the linear output ``y_eq + C (x
    - x_eq)``, so a path through ``+-pi`` (or winding on) is tracked the
    short way round, and a reference shifted by ``2 pi`` gives the same
    torques.

    Parameters
    ----------
    system : Model
        The model (its parameter values are used; the plant may differ).
    Q : array_like, optional
        State weight, ``(n + p) x (n + p)`` with integral action (the last
        entries weight the integral states), else ``n x n``. Default:
        ``1e3 C^T C + 1e-2 I`` on the states (an output error of about
        0.03 rad costs as much as 1 V of input) and ``1e5`` on each integral
        (which puts the integrator pole near ``-sqrt(1e5 / 1e3) = -10``).
    R : float or array_like, optional
        Input weight, ``m x m``, default the identity (per V^2).
    integral_action : bool, default True
        Add the integrators on the tracking errors (zero steady-state error
        under constant disturbances and model errors).
    xeq, ueq : array_like, optional
        Operating point, an equilibrium (default: the origin, and the input
        that makes it an equilibrium if there is one; see
        :func:`operating_point`).
    feedforward : {"auto", "flat", "static", "none"}, default "auto"
        ``"flat"``: the full state reference from the paths and their
        derivatives (:func:`flat_reference_map`, needs linear relative
        degrees adding up to ``n``); ``"static"``: the steady state for
        ``yd[0]`` only; ``"none"`` is refused (with ``x_ref = xeq`` and
        ``u_ref = ueq`` the controller would never read ``yd``: its
        integrators integrate ``C (x - xeq)``, so it regulates to the
        operating point instead of tracking). ``"auto"`` takes ``"flat"``
        when possible, else ``"static"``.
    params : mapping, optional
        Parameter overrides of the design model, by name.
    name : str, default "lqr"
        Block name.

    Returns
    -------
    control.InterconnectedSystem
        Inputs: the plant's state names, then the reference signals
        (``yd[0] .. yd[k]``, ``k = n`` for ``"flat"``, else 0; per output for
        several); outputs named like the plant's inputs; one state per
        output (the integrators) with integral action. ``design`` is its
        :class:`LQRDesign` (gain, weights, closed-loop poles, reference map,
        linearization) and ``K`` the gain.

    Raises
    ------
    DesignError
        If the operating point is not an equilibrium, an output has a zero
        gradient there (e.g. ``x1**2 + x3**2`` at the origin), the weights
        have wrong shapes or are not symmetric, the requested feed-forward
        is impossible, or ``feedforward="none"``.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> ctrl = lqr_tracker(flexible_joint())
    >>> ctrl.input_labels[:4], ctrl.input_labels[-1], ctrl.output_labels
    (['x1', 'x2', 'x3', 'x4'], 'yd[4]', ['u'])
    >>> bool(max(ctrl.design.poles.real) < 0)
    True
    """
    if not is_model(system):
        raise DesignError(
            f"a linear design needs an AffineSystem model, got {type(system).__name__}"
        )
    integral_action = check_bool(integral_action, "integral_action")
    mode = check_choice(feedforward, "feedforward", ["auto", "flat", "static", "none"])
    if mode == "none":
        raise DesignError(
            'feedforward="none" cannot track: with x_ref = xeq and u_ref = ueq '
            "the LQR never reads yd (its integrators integrate C (x - xeq)), so it "
            'holds the operating point; use feedforward="static" (the steady '
            'state for yd) or "flat" (yd and its derivatives), or "auto"'
        )
    name = check_name(name)
    x, u = _operating_inputs(system, xeq, ueq, params)
    check_equilibrium(system, x, u, params)
    A, B, C = system_jacobians(system, x, u, params)
    check_outputs(system, x, u, params, A, B, C)
    # a robot with continuous joints: the design in tangent coordinates
    chart = system.tangent_chart(x) if hasattr(system, "tangent_chart") else None
    names, x_design = system.state_names, x
    if chart is not None:
        A, B, C = system.jacobians(x, u, params, coordinates="tangent")
        names = chart.output_labels
        x_design = np.asarray(chart.output(0.0, [], x), dtype=float)
    n, m, p = len(names), system.ninputs, system.noutputs
    degrees = linear_degrees(A, B, C)
    model = ct.ss(
        A, B, np.eye(n), 0, inputs=list(system.inputs), outputs=names, states=names
    )
    Cint = C if integral_action else None
    nq = n + p if integral_action else n
    Q = (
        _default_q(C, integral_action)
        if Q is None
        else np.atleast_2d(check_real_array(Q, "Q"))
    )
    R = np.eye(m) if R is None else np.atleast_2d(check_real_array(R, "R"))
    _check_weights(Q, R, nq, n, m, integral_action)
    try:
        K, _, poles = ct.lqr(model, Q, R, integral_action=Cint)
    except (ValueError, np.linalg.LinAlgError, ct.ControlArgument) as exc:
        raise DesignError(f"the LQR problem has no solution: {exc}") from exc
    xd = [f"xd[{i}]" for i in range(n)]
    ud = ["ud"] if m == 1 else [f"ud[{j}]" for j in range(m)]
    feedback, _ = ct.create_statefbk_iosystem(
        model,
        K,
        integral_action=Cint,
        xd_labels=xd,
        ud_labels=ud,
        outputs=list(system.inputs),
        states=(["z"] if p == 1 else [f"z[{i}]" for i in range(p)])
        if integral_action
        else None,
        name=f"{name}_fb",
    )
    F = None
    if mode == "flat" or (mode == "auto" and degrees and sum(degrees) == n and m == p):
        try:
            F = _flat_map(A, B, C)
        except DesignError:  # auto: singular at the operating point, static
            if mode == "flat":
                raise
    if F is None:
        mode, F, orders = "static", _static_map(A, B, C), (0,) * p
    else:
        mode, orders = "flat", degrees
    ff = _feedforward(
        system, F, orders, x, u, params, xd, ud, name, (names, x_design, C)
    )
    references = [s for s in ff.input_labels if s not in names]
    ctrl = ct.interconnect(
        [ff, feedback] if chart is None else [chart, ff, feedback],
        inputs=[*system.state_names, *references],
        outputs=list(system.inputs),
        name=name,
    )
    ctrl.design = LQRDesign(
        K=np.asarray(K),
        Q=Q,
        R=R,
        poles=np.asarray(poles),
        integral_action=integral_action,
        feedforward=mode,
        reference_map=F,
        linearization=ct.ss(
            A,
            B,
            np.vstack([C, np.eye(n)]),
            0,
            inputs=list(system.inputs),
            outputs=[*system.output_names, *names],
            states=names,
            name=f"{system.name}_lin",
        ),
        xeq=x,
        ueq=u,
    )
    ctrl.K = np.asarray(K)
    return ctrl


def mimo_lqr_tracker(
    system,
    Q=None,
    R=None,
    xeq=None,
    name: str = "lqr",
) -> ct.InterconnectedSystem:
    """The LQR tracker without integral action and with the flat feed-forward.

    :func:`lqr_tracker` with ``integral_action=False``, ``feedforward="flat"``
    and ``Q = 100 I`` by default, the joint-space LQR baseline of the arms::

        u = ueq + du_ref - K (x - xeq - dx_ref)

    For a linear plant started on the reference this tracks exactly; for a
    nonlinear one it is the usual linear baseline.

    Parameters
    ----------
    system : Model
        As many inputs as outputs, linear relative degrees adding up to ``n``.
    Q : array_like, optional
        State weight (default ``100 I``).
    R : array_like, optional
        Input weight (default ``I``).
    xeq : sequence of float, optional
        The equilibrium (default: origin).
    name : str, default "lqr"
        Block name.

    Returns
    -------
    control.InterconnectedSystem
        As :func:`lqr_tracker`; its ``K`` attribute is the gain.

    Raises
    ------
    DesignError
        If the model is not square, ``sum(r_i) < n``, ``xeq`` is not an
        equilibrium or the weights have wrong shapes.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> lqr = zd.mimo_lqr_tracker(zd.plants.two_link_arm(), xeq=[-1.5708, 0, 0, 0])
    >>> lqr.output_labels, lqr.K.shape
    (['tau1', 'tau2'], (2, 4))
    """
    n = system.nstates if is_model(system) else 0
    return lqr_tracker(
        system,
        Q=100.0 * np.eye(n) if Q is None else Q,
        R=R,
        integral_action=False,
        xeq=xeq,
        feedforward="flat",
        name=name,
    )
