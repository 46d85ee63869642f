"""PID baselines: one PID per output, tuned on the linearization for one.

:func:`pid_controller` tunes a PID with filtered derivative on the
linearized single-output plant (a phase-margin target, python-control's
margins); :func:`decentralized_pid` puts one PID with given gains on each
error of a square model (the joint-space baseline of arms). Both read the
loop errors (``e``, or ``e1 .. ep``) and output the plant's input names, so
they plug into :func:`~zdcontrol.closed_loop`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from ..base.validation import check_real, check_real_array
from ..exceptions import ArgumentError, ArgumentTypeError, DesignError
from ..model.base import is_model, require_siso
from .block import check_name
from .linearization import check_outputs, linearize, point, system_jacobians
from .loop_signals import loop_signals

__all__ = ["PIDDesign", "decentralized_pid", "pid_controller"]


@dataclass(frozen=True, eq=False)
class PIDDesign:
    """The design record of a PID controller (its ``design`` attribute).

    Built by :func:`pid_controller`. Each parameter is kept as the attribute
    of the same name. The margins are those of the linear loop ``L = C G``
    from :func:`control.stability_margins`.

    Parameters
    ----------
    kp, ki, kd, tf : float
        Gains and derivative filter time constant.
    crossover : float or None
        The gain crossover frequency the tuning aimed at (None for given
        gains).
    gain_margin : float
        The smallest gain margin over all phase crossovers (absolute).
    phase_margin : float
        Phase margin, degrees.
    stability_margin : float
        Smallest distance of the Nyquist curve to -1.
    phase_crossover, gain_crossover : float
        Frequencies of ``gain_margin`` and ``phase_margin`` (rad/s).
    poles : numpy.ndarray
        Poles of the linear closed loop (``control.feedback(G, C)``).
    linearization : control.StateSpace
        The linear model the design is made on.
    xeq, ueq : numpy.ndarray
        The operating point.

    Examples
    --------
    The margins of the tuned PID on the paper's plant:

    >>> import zdcontrol as zd
    >>> d = zd.pid_controller(zd.plants.flexible_joint()).design
    >>> bool(d.gain_margin >= 2.0 and abs(d.phase_margin - 60) < 0.5)
    True
    """

    kp: float
    ki: float
    kd: float
    tf: float
    crossover: float | None
    gain_margin: float
    phase_margin: float
    stability_margin: float
    phase_crossover: float
    gain_crossover: float
    poles: np.ndarray
    linearization: ct.StateSpace
    xeq: np.ndarray
    ueq: np.ndarray


def _pid_bracket(w, td, ratio: float, N: float):
    s = 1j * w
    return 1 + 1 / (s * ratio * td) + s * td / (1 + s * td / N)


def _frequency_response(lin: ct.StateSpace, ws: np.ndarray) -> np.ndarray:
    return np.asarray(lin[0, 0](1j * ws), dtype=complex).reshape(-1)


def _pid_at(wc: float, Gjw: complex, phase: float, pm, ratio, N):
    """PID gains giving the phase margin ``pm`` (rad) at crossover ``wc``.

    ``Gjw`` is the plant's response at ``wc`` and ``phase`` its unwrapped
    phase there.
    """
    lead = -math.pi + pm - phase
    grid = np.logspace(-6, 4, 2000) / wc
    phases = np.angle(_pid_bracket(wc, grid, ratio, N))
    top = int(np.argmax(phases))
    if not phases[0] < lead < phases[top]:
        return None
    td = brentq(
        lambda v: np.angle(_pid_bracket(wc, v, ratio, N)) - lead, grid[0], grid[top]
    )
    kp = 1.0 / abs(_pid_bracket(wc, td, ratio, N) * Gjw)
    return kp, kp / (ratio * td), kp * td, td / N


def _pid_law(kp: float, ki: float, kd: float, tf: float) -> ct.TransferFunction:
    """``C(s) = kp + ki/s + kd s/(tf s + 1)``."""
    s = ct.tf("s")
    return kp + ki / s + kd * s / (tf * s + 1)


def _pid_block(gains, inputs, outputs, name) -> ct.StateSpace:
    """``u_j = -C_j(s) e_j``, one PID per (error, command) pair."""
    blocks = [ct.ss(-_pid_law(*g)) for g in gains]
    return ct.ss(ct.append(*blocks), inputs=inputs, outputs=outputs, name=name)


def _linear_loop(lin: ct.StateSpace, gains) -> tuple[np.ndarray, tuple]:
    """Poles of ``feedback(G, C)`` and the margins of ``L = C G`` (python-control).

    ``u = -C(s) e`` with ``e = y - yd`` is negative feedback of ``C`` around
    ``G = y/u``. The gain margin is the smallest over all phase crossovers.
    """
    G = ct.ss(lin[0, 0])
    C = ct.ss(_pid_law(*gains))
    poles = np.asarray(ct.feedback(G, C).poles())
    gm, pm, sm, wpc, wgc, _ = ct.stability_margins(C * G, returnall=True)
    gm, wpc = np.asarray(gm, dtype=float), np.asarray(wpc, dtype=float)
    pm, wgc = np.asarray(pm, dtype=float), np.asarray(wgc, dtype=float)
    i = int(np.argmin(gm)) if gm.size else None
    j = int(np.argmin(np.abs(pm))) if pm.size else None
    margins = (
        math.inf if i is None else float(gm[i]),
        math.inf if j is None else float(pm[j]),
        float(np.min(sm)) if np.size(sm) else math.inf,
        math.nan if i is None else float(wpc[i]),
        math.nan if j is None else float(wgc[j]),
    )
    return poles, margins


def _auto_crossover(lin, pm, gain_margin, ratio, N):
    ws = np.logspace(-3, 4, 1400)
    Gjw = _frequency_response(lin, ws)
    phase = np.unwrap(np.angle(Gjw))
    beyond = np.flatnonzero(phase < -math.pi + pm)
    top = min(beyond[0] + 150, ws.size - 1) if beyond.size else ws.size - 1
    for i in reversed(range(max(top - 600, 0), top + 1, 3)):
        design = _pid_at(ws[i], Gjw[i], phase[i], pm, ratio, N)
        if design is None:
            continue
        poles, margins = _linear_loop(lin, design)
        if np.all(poles.real < 0) and margins[0] >= gain_margin:
            return float(ws[i]), design
    raise DesignError(
        f"no crossover frequency gives a {math.degrees(pm):.0f} deg phase margin "
        f"with a gain margin >= {gain_margin}; give the gains or a crossover"
    )


def pid_controller(
    system,
    kp: float | None = None,
    ki: float | None = None,
    kd: float | None = None,
    tf: float | None = None,
    phase_margin: float = 60.0,
    crossover: float | None = None,
    gain_margin: float = 2.0,
    ti_td_ratio: float = 4.0,
    N: float = 10.0,
    xeq=None,
    ueq=None,
    params: Mapping[str, float] | None = None,
    name: str = "pid",
) -> ct.StateSpace:
    """A PID with filtered derivative acting on ``e``, tuned on the linearization.

    ``u = -(Kp + Ki/s + Kd s/(Tf s + 1)) e`` with ``e = y - yd[0]``. For a
    square model with several outputs, one such PID per output with the
    given gains (:func:`decentralized_pid`); the tuning is single-output.

    Tuning (when the gains are not all given) is by a phase-margin target on
    the linearized model ``G(s)`` (``y/u`` at the operating point): with the
    usual ratios ``Ti = Kp/Ki = ti_td_ratio * Td`` and ``Tf = Td / N``
    (``Td = Kd/Kp``), at a crossover ``wc`` the PID must add the phase
    ``-180 deg + phase_margin - arg G(j wc)``, which fixes ``Td`` (the
    phase of ``1 + 1/(j w Ti) + j w Td/(1 + j w Td/N)`` rises monotonically
    with ``Td`` up to its maximum; the smallest solution is taken), and
    ``|C(j wc) G(j wc)| = 1`` fixes ``Kp``. Without ``crossover``, the
    highest ``wc`` is taken for which this design has a gain margin of at
    least ``gain_margin`` and a stable closed loop (a log-spaced scan up
    to about five times the frequency where the plant's phase reaches
    ``-180 deg + phase_margin``).

    Parameters
    ----------
    system : Model
        The design model.
    kp, ki, kd : float, optional
        Gains. If all three are given, no tuning is done (for several
        outputs: one gain or one per output each, required).
    tf : float, optional
        Derivative filter time constant (default: from the tuning, or
        ``kd / (kp N)`` for given gains, or ``1e-3`` when ``kp = 0``).
    phase_margin : float, default 60.0
        Target phase margin, in degrees.
    crossover : float, optional
        Gain crossover frequency in rad/s (default: see above).
    gain_margin : float, default 2.0
        Minimum gain margin (absolute, 2 = 6 dB) of the automatic crossover.
    ti_td_ratio : float, default 4.0
        ``Ti / Td`` (4 is the classical Ziegler-Nichols ratio).
    N : float, default 10.0
        Derivative filter ratio ``Td / Tf``.
    xeq, ueq : array_like, optional
        Operating point of the linearization (default: origin). The
        integrator absorbs the equilibrium input, so no offset is added.
    params : mapping, optional
        Parameter overrides of the design model.
    name : str, default "pid"
        Block name.

    Returns
    -------
    control.StateSpace
        Input ``e``, output named like the plant's input (``u``), two
        states. ``design`` is its :class:`PIDDesign` (gains, margins and poles
        of the linear loop from python-control); for several outputs the
        block of :func:`decentralized_pid`.

    Raises
    ------
    ArgumentTypeError
        For arguments of the wrong type (a gain given as a string, ...).
    ArgumentError
        For NaN/inf or out-of-range numbers (a negative gain, a phase margin
        outside (0, 90) deg, a gain margin < 1).
    DesignError
        If the output gradient vanishes at the operating point, only some
        gains are given, no crossover meets the targets, the given crossover
        cannot reach the phase margin, or tuning is asked for several
        outputs.

    Examples
    --------
    >>> from zdcontrol.plants import flexible_joint
    >>> pid = pid_controller(flexible_joint())
    >>> pid.input_labels, pid.output_labels
    (['e'], ['u'])
    >>> bool(pid.design.gain_margin >= 2.0)
    True
    >>> round(pid.design.phase_margin)
    60
    """
    if is_model(system) and system.noutputs > 1:
        if any(v is None for v in (kp, ki, kd)):
            raise DesignError(
                f"PID tuning for several outputs: {system.name} has "
                f"{system.noutputs} outputs and the tuning is single-output so far; "
                "give kp, ki and kd (one value, or one per output)"
            )
        return decentralized_pid(system, kp, ki, kd, 0.01 if tf is None else tf, name)
    system = require_siso(system, "PID tuning")
    name = check_name(name)
    ratio = check_real(ti_td_ratio, "ti_td_ratio", low=0, low_open=True)
    N = check_real(N, "N", low=0, low_open=True)
    gain_margin = check_real(gain_margin, "gain_margin", low=1)
    tf_given = None if tf is None else check_real(tf, "tf", low=0, low_open=True)
    x, u = point(system, xeq, ueq)
    given = [
        None if v is None else check_real(v, k, low=0)
        for k, v in (("kp", kp), ("ki", ki), ("kd", kd))
    ]
    wc = None
    fixed = [v for v in given if v is not None]
    if 0 < len(fixed) < 3:
        raise DesignError("give all of kp, ki, kd, or none of them (to tune)")
    if not fixed:
        pm_deg = check_real(
            phase_margin, "phase_margin", low=0, high=90, low_open=True, high_open=True
        )
        pm = math.radians(pm_deg)
    lin = linearize(system, x, u, params)
    check_outputs(system, x, u, params, *system_jacobians(system, x, u, params))
    if fixed:
        p_, i_, d_ = fixed
        default_tf = d_ / (p_ * N) if p_ > 0 and d_ > 0 else 1e-3
        gains = (p_, i_, d_, default_tf if tf_given is None else tf_given)
    else:
        if crossover is not None:
            wc = check_real(crossover, "crossover", low=0, low_open=True)
            ws = np.logspace(math.log10(wc) - 5, math.log10(wc), 500)
            Gjw = _frequency_response(lin, ws)
            phase = float(np.unwrap(np.angle(Gjw))[-1])
            design = _pid_at(wc, Gjw[-1], phase, pm, ratio, N)
            if design is None:
                raise DesignError(
                    f"a PID cannot give a {pm_deg} deg phase margin at "
                    f"{wc} rad/s on this plant (the phase it must add is "
                    "outside its range); choose another crossover"
                )
        else:
            wc, design = _auto_crossover(lin, pm, gain_margin, ratio, N)
        p_, i_, d_, tf_tuned = design
        gains = (p_, i_, d_, tf_tuned if tf_given is None else tf_given)
    pid = _pid_block([gains], ["e"], list(system.inputs), name)
    poles, (gm, pm_out, sm, wpc, wgc) = _linear_loop(lin, gains)
    pid.design = PIDDesign(
        kp=gains[0],
        ki=gains[1],
        kd=gains[2],
        tf=gains[3],
        crossover=wc,
        gain_margin=gm,
        phase_margin=pm_out,
        stability_margin=sm,
        phase_crossover=wpc,
        gain_crossover=wgc,
        poles=poles,
        linearization=lin,
        xeq=x,
        ueq=u,
    )
    return pid


def decentralized_pid(
    system,
    kp,
    ki,
    kd,
    tf: float = 0.01,
    name: str = "pid",
) -> ct.StateSpace:
    """One PID per output of a square model, the joint-space baseline of arms.

    Input ``j`` (the ``j``-th plant input, e.g. the torque of joint ``j``)
    is ``u_j = -(kp_j e_j + ki_j int e_j + kd_j de_j/dt)`` with ``e_j`` the
    loop error ``y_j - yd_j`` (``e1, e2, ...``; ``e`` for one output, see
    :mod:`zdcontrol.blocks.loop`) and the derivative filtered by ``1/(tf s
    + 1)``; no model is used.

    Parameters
    ----------
    system : Model
        With as many inputs as outputs.
    kp, ki, kd : float or sequence of float
        Gains, one per joint (or one for all), ``>= 0``.
    tf : float, default 0.01
        Derivative filter time constant, > 0.
    name : str, default "pid"
        Block name.

    Returns
    -------
    control.StateSpace
        Inputs ``e1 .. ep`` (``e`` for one output), outputs the plant's input
        names.

    Raises
    ------
    DesignError
        If the model has not as many inputs as outputs.
    ArgumentError
        For gains of the wrong count, negative, NaN or infinite.

    Examples
    --------
    >>> import zdcontrol as zd
    >>> pid = decentralized_pid(zd.plants.two_link_arm(), 100, 10, 20)
    >>> pid.input_labels, pid.output_labels
    (['e1', 'e2'], ['tau1', 'tau2'])
    """
    if not is_model(system):
        raise ArgumentTypeError(
            f"system must be an AffineSystem, got {type(system).__name__}"
        )
    p = system.noutputs
    if system.ninputs != p:
        raise DesignError(
            f"decentralized_pid needs as many inputs as outputs; {system.name} has "
            f"{system.ninputs} input(s) and {p} output(s)"
        )
    tf = check_real(tf, "tf", low=0, low_open=True)
    gains = []
    for label, value in (("kp", kp), ("ki", ki), ("kd", kd)):
        array = check_real_array(value, label).ravel()
        if array.size == 1:
            array = np.full(p, float(array[0]))
        if array.size != p or np.any(array < 0):
            raise ArgumentError(
                f"{label} must be one gain >= 0 or {p} of them (one per joint), "
                f"got {value!r}"
            )
        gains.append(array)
    per_output = [(gains[0][j], gains[1][j], gains[2][j], tf) for j in range(p)]
    errors = list(loop_signals(system.output_names, system.inputs).errors)
    return _pid_block(per_output, errors, list(system.inputs), check_name(name))
