"""Sampled-data simulation: a continuous plant with a discrete controller.

One :func:`control.interconnect` cannot mix a continuous plant with a
discrete-time controller (python-control requires one ``dt``), so
:func:`simulate_sampled` runs the hybrid loop itself, through the one run
path: its arguments go through the run plan of every entry point
(:mod:`zdcontrol.sim.plan`), the plant is the fused backend's
(:class:`~zdcontrol.CompiledLoop` of ``plant.to_iosys()``, cached by
content) and its response is built by the one builder
(:mod:`zdcontrol.sim.response`), with ``outcome`` and ``info``. At each
sample ``t_k = t_0 + k T``:

1. the measured states are read (quantized to encoder counts, plus seeded
   Gaussian noise, when asked) and, with an observer, turned into an
   estimate of the full state;
2. the sampled controller's step gives the value to hold (see
   :func:`~zdcontrol.digital.sampled`; its guards, ``umax`` included, are
   checked at the sample), applied at once or, with ``delay=1``, one sample
   later (a computation delay);
3. the plant is integrated over ``[t_k, t_k + T]`` under the held (and
   saturated) input with LSODA (:func:`zdcontrol.sim.fused_run.run_scipy`),
   recording the requested output times on the way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Literal

import control as ct
import numpy as np

from ..base.outcome import RunOutcome, divergence_error
from ..base.validation import check_choice, check_int, check_real
from ..blocks.law import reference_values
from ..blocks.observers import SampledObserver, _measured
from ..blocks.sampled import METHODS, SampledController, sampled
from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    ModelError,
    SingularityError,
)
from ..model.affine import AffineSystem
from .cache import compiled_for
from .fused_run import run_scipy
from .plan import make_plan
from .response import RunInfo, deliver, response
from .signature import LoopSignature

__all__ = ["simulate_sampled"]


def _plant_x0(plant: AffineSystem, initial_state, controller) -> tuple:
    """The plant's initial state (names or a vector) and the controller's ``u``."""
    if not isinstance(initial_state, Mapping) or "u" not in initial_state:
        return initial_state, None
    if "u" not in controller.state_labels:
        raise ArgumentError(
            f"unknown state 'u' in initial_state; known: {plant.state_names} "
            f"(controller {controller.name} has no state u)"
        )
    rest = {k: v for k, v in initial_state.items() if k != "u"}
    return rest, check_real(initial_state["u"], "initial_state['u']")


def _controller(controller, dt: float, method) -> SampledController:
    if isinstance(controller, SampledController):
        if method is not None:
            raise ArgumentError(
                f"controller {controller.name} is already sampled with method "
                f"{controller.method!r}; drop method= or pass the continuous "
                "controller"
            )
        if not math.isclose(controller.dt, dt, rel_tol=1e-12):
            raise ArgumentError(
                f"controller {controller.name} is sampled with dt = "
                f"{controller.dt:g} but the loop runs at dt = {dt:g}; sample it "
                "again with the loop's dt"
            )
        return controller
    return sampled(controller, dt, method=method or "zoh")


def _check_observer(observer, plant: AffineSystem, dt: float):
    if observer is None:
        return None
    if not isinstance(observer, SampledObserver):
        raise ArgumentTypeError(
            "observer must be a sampled observer, "
            "extended_observer(plant, dt=...), got "
            f"{type(observer).__name__}"
            + (
                " (a continuous observer: give it dt)"
                if hasattr(observer, "gain")
                else ""
            )
        )
    if observer.plant.state_names != plant.state_names:
        raise ArgumentError(
            f"observer {observer.name} estimates the states "
            f"{observer.plant.state_names}, not those of {plant.name} "
            f"{plant.state_names}; build it from the same plant"
        )
    if not math.isclose(observer.dt, dt, rel_tol=1e-12):
        raise ArgumentError(
            f"observer {observer.name} is sampled with dt = {observer.dt:g} but "
            f"the loop runs at dt = {dt:g}; build it with the loop's dt"
        )
    return observer


def simulate_sampled(
    plant: AffineSystem,
    controller,
    reference,
    dt: float,
    timepts,
    *,
    initial_state=None,
    method: Literal["zoh", "euler", "taylor"] | None = None,
    delay: int = 0,
    quantization: int | None = None,
    noise: float | None = None,
    seed: int = 0,
    saturation: float | None = None,
    observer: SampledObserver | None = None,
    measured: Sequence[str] | None = None,
    params: Mapping[str, float] | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    backend: Literal["auto", "python", "numba", "compiled"] = "auto",
    divergence_bound: float | None = None,
    on_failure: Literal["raise", "return"] = "raise",
) -> ct.TimeResponseData:
    """Simulate a continuous plant under a sampled controller and a ZOH.

    Parameters
    ----------
    plant : AffineSystem
        The plant (integrated between samples).
    controller : ControllerBlock or SampledController
        A continuous ZD/ZGD/GD controller (sampled here with ``method``) or
        the result of :func:`~zdcontrol.digital.sampled` at the same ``dt``.
    reference : control.InputOutputSystem
        The reference generator (:func:`~zdcontrol.reference`) with outputs
        ``yd[0] .. yd[r]``.
    dt : float
        Sample period ``T`` (s), > 0.
    timepts : array_like
        Increasing output times; the samples run from ``timepts[0]`` on.
    initial_state : dict or array_like, optional
        Plant state (array), or a dict of plant state names and ``u`` (the
        ZGD/GD controller's state); default 0 and the controller's ``u0``.
    method : {"zoh", "euler", "taylor"}, optional
        The hold rule for a continuous controller (default ``"zoh"``).
    delay : {0, 1}, default 0
        1: the value computed at ``t_k`` is applied from ``t_{k+1}`` on (a
        one-sample computation delay; 0 is applied before that).
    quantization : int, optional
        Encoder counts per revolution: the measured signals are rounded to
        multiples of ``2 pi / quantization``.
    noise : float, optional
        Standard deviation of Gaussian noise added to each measured signal
        at each sample (after quantization).
    seed : int, default 0
        Seed of the noise generator (:func:`numpy.random.default_rng`).
    saturation : float, optional
        Actuator limit: the plant sees the held value clipped to
        ``[-saturation, saturation]``.
    observer : SampledObserver, optional
        From :func:`~zdcontrol.digital.extended_observer` with this ``dt``:
        the controller then reads its estimate instead of the plant state.
    measured : sequence of str, optional
        The measured states (default: the observer's, else those ``h``
        depends on, ``x1`` and ``x3`` for the flexible joint). Without an
        observer the controller reads these measured values and the other
        states exactly.
    params : mapping of str to float, optional
        Plant parameter overrides (the controller keeps its model's).
    rtol, atol : float
        Tolerances of LSODA over each interval.
    backend : {"auto", "python", "numba", "compiled"}, default "auto"
        How the plant's fused right-hand side is evaluated (as
        :func:`~zdcontrol.simulate`; the same numbers either way).
    divergence_bound : float, optional
        Stop the run as diverged when a plant state (at a solver step), the
        command ``u`` (at a sample) or an output (at an output time) exceeds
        it in magnitude.
    on_failure : {"raise", "return"}, default "raise"
        On a failed run, raise its error, or return the response truncated
        to the output times before the failure, with ``resp.outcome``.

    Returns
    -------
    control.TimeResponseData
        Outputs ``y``, ``yd``, ``e`` (the plant's ``output_error``: ``y -
        yd``, or wrapped for an angle), ``u`` (the held command, after the
        delay, before the saturation) and the plant states, as
        :func:`~zdcontrol.closed_loop` and :func:`~zdcontrol.simulate` name
        them; with an observer also ``xhat[i]`` (the estimate held since the
        last sample). ``resp.outcome`` and ``resp.info`` as
        :func:`~zdcontrol.simulate`; attributes ``dt``, ``method``,
        ``samples`` and ``cost_per_sample`` (wall seconds per sample).

    Raises
    ------
    ArgumentTypeError, ArgumentError
        For arguments of the wrong type or value (see the bad-input tests).
    SingularityError
        With ``on_failure="raise"``, if a guard of the law trips at a sample
        (its divisor below the tolerance, or the command beyond ``umax``).
    DivergenceError
        With ``on_failure="raise"``, if a signal leaves the divergence bound.
    SimulationError
        With ``on_failure="raise"``, if the plant's model is not finite or
        the integrator fails over an interval.

    See Also
    --------
    sampled : The discrete-time controller.
    extended_observer : Full state from the measured angles.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> from zdcontrol.digital import simulate_sampled
    >>> plant = zd.plants.flexible_joint()
    >>> resp = simulate_sampled(plant, zd.zd_controller(plant, 10),
    ...                         zd.reference("pi*sin(t)/4 + pi/4", 4), 1e-3,
    ...                         np.linspace(0, 2, 201))
    >>> resp.output_labels
    ['y', 'yd', 'e', 'u', 'x1', 'x2', 'x3', 'x4']
    >>> bool(abs(resp.outputs[2, -1]) < 1e-2)
    True
    """
    if not isinstance(plant, AffineSystem) or plant.ninputs != 1:
        raise ArgumentTypeError(
            "plant must be a single-input zdcontrol AffineSystem, got "
            f"{type(plant).__name__}"
        )
    period = check_real(dt, "dt", low=0.0, low_open=True)
    if method is not None:
        check_choice(method, "method", METHODS)
    ctrl = _controller(controller, period, method)
    if ctrl.law.system.state_names != plant.state_names:
        raise ArgumentError(
            f"controller {ctrl.name} reads the states {ctrl.law.system.state_names}, "
            f"not those of {plant.name} {plant.state_names}"
        )
    delay = check_int(delay, "delay", low=0)
    if delay not in (0, 1):
        raise ArgumentError(f"delay must be 0 or 1 (samples), got {delay}")
    qstep = None
    if quantization is not None:
        counts = check_int(quantization, "quantization", low=1)
        qstep = 2.0 * math.pi / counts
    sigma = 0.0 if noise is None else check_real(noise, "noise", low=0.0)
    seed = check_int(seed, "seed", low=0)
    umax = (
        math.inf
        if saturation is None
        else check_real(saturation, "saturation", low=0.0, low_open=True)
    )
    obs = _check_observer(observer, plant, period)
    names = obs.measured if obs is not None else _measured(plant, measured)
    if obs is not None and measured is not None and list(measured) != names:
        raise ArgumentError(
            f"measured {list(measured)} differs from the observer's {names}"
        )
    block = plant.to_iosys()
    x_given, u0 = _plant_x0(plant, initial_state, ctrl)
    plan = make_plan(
        block,
        timepts,
        initial_state=x_given,
        params=params,
        backend=backend,
        method="LSODA",
        rtol=rtol,
        atol=atol,
        divergence_bound=divergence_bound,
        on_failure=on_failure,
    )
    if plan.backend == "control":
        raise ArgumentError(
            "simulate_sampled integrates the plant's fused model: use backend="
            "'auto', 'python', 'numba' or 'compiled'"
        )
    compiled, reason, spent = compiled_for(block, plan.backend)
    if compiled is None:
        raise ModelError(f"cannot fuse the plant {plant.name}: {reason}")
    T, options = plan.timepts, plan.options
    x = plan.initial_states[0].copy()
    p = compiled.param_vector(compiled.known_params(plan.params[0]))
    fn = compiled.functions()
    zc = ctrl.initial_vector()
    if u0 is not None:
        zc[0] = u0
    idx = [plant.state_names.index(m) for m in names]
    t0, tf = float(T[0]), float(T[-1])
    nsamp = max(1, math.ceil((tf - t0) / period - 1e-9))
    tk = t0 + period * np.arange(nsamp + 1)
    refnames = ctrl.law.input_names[plant.nstates :]
    R = reference_values(reference, refnames, tk[:-1])
    yd_out = reference_values(reference, ["yd[0]"], T)[0]
    rng = np.random.default_rng(seed)
    bounds = np.searchsorted(T, tk - 1e-9 * period, side="left")
    bound = options.divergence_bound

    nx = plant.nstates
    X = np.full((nx, T.size), np.nan)
    Yp = np.full((1, T.size), np.nan)
    U = np.full(T.size, np.nan)
    XH = np.full((nx, T.size), np.nan) if obs is not None else None
    pending = 0.0
    prior = None
    outcome = RunOutcome("ok", tf)
    start = time.perf_counter()
    done = 0
    for k in range(nsamp):
        m = x[idx]
        if qstep is not None:
            m = qstep * np.round(m / qstep)
        if sigma:
            m = m + rng.normal(0.0, sigma, len(idx))
        if obs is not None:
            prior = obs.initial_estimate(m) if prior is None else prior
            xc = obs.correct(prior, m)
        else:
            xc = x.copy()
            xc[idx] = m
        try:
            command, zc = ctrl.step(float(tk[k]), zc, np.concatenate([xc, R[:, k]]))
        except SingularityError as exc:
            outcome = RunOutcome.from_error(exc)
            break
        if delay:
            held, pending = pending, command
        else:
            held = command
        if not abs(held) <= bound:
            error = divergence_error(
                f"{ctrl.name}-sampled-loop", "u", held, float(tk[k]), x, bound
            )
            outcome = RunOutcome.from_error(error)
            break
        applied = min(max(held, -umax), umax)
        if obs is not None:
            prior = obs.predict(xc, applied)
        lo, hi = bounds[k], (bounds[k + 1] if k + 1 < nsamp else T.size)
        inside = T[lo:hi]
        eps = 1e-9 * period
        at_start = inside - tk[k] <= eps
        at_end = tk[k + 1] - inside <= eps
        inner = ~at_start & ~at_end
        grid = np.concatenate([[tk[k]], inside[inner], [tk[k + 1]]])
        hold = np.full((1, grid.size), applied)
        single = run_scipy(fn, compiled.meta, grid, x, p, hold, options)
        at = np.full((inside.size, nx), np.nan)
        at[at_start] = x
        at[at_end & ~at_start] = single.X[:, -1]
        at[inner] = single.X[:, 1:-1].T
        X[:, lo:hi] = at.T
        Yp[:, lo:hi] = _plant_output(single, at_start, at_end, inner, inside.size)
        U[lo:hi] = held
        if XH is not None:
            XH[:, lo:hi] = xc[:, None]
        done = k + 1
        if not single.outcome.ok:
            outcome = single.outcome
            break
        x = single.X[:, -1]
    cost = (time.perf_counter() - start) / max(1, done)
    y = Yp[0]
    e = [
        plant.output_error(0, float(a), float(b))
        for a, b in zip(y, yd_out, strict=True)
    ]
    outputs = [y, yd_out, np.array(e, dtype=float), U, *X]
    labels = ["y", "yd", "e", "u", *plant.state_names]
    if XH is not None:
        outputs += list(XH)
        labels += [f"xhat[{i}]" for i in range(nx)]
    Y = np.array(outputs)
    sig = LoopSignature(
        name=f"{ctrl.name}-sampled-loop",
        state_labels=tuple(plant.state_names),
        input_labels=(),
        output_labels=tuple(labels),
        issiso=False,
        defaults=tuple(float(v) for v in plan.initial_states[0]),
        short={},
        params=plan.signature.params,
        param_values=plan.signature.param_values,
    )
    outcome = _output_bound(sig, T, X, Y, bound, outcome)
    info = RunInfo(compiled.backend, spent, time.perf_counter() - start, "LSODA")
    resp = response(sig, T, X, Y, np.zeros((0, T.size)), outcome, info, plan.params[0])
    resp.dt = period
    resp.method = ctrl.method
    resp.samples = nsamp
    resp.cost_per_sample = cost
    return deliver([resp], plan.on_failure)[0]


def _plant_output(single, at_start, at_end, inner, size):
    """The plant's output ``y`` at the output times inside one hold interval."""
    y = np.full((1, size), np.nan)
    y[:, at_start] = single.Y[:1, :1]
    y[:, at_end & ~at_start] = single.Y[:1, -1:]
    y[:, inner] = single.Y[:1, 1:-1]
    return y


def _output_bound(sig, T, X, Y, bound, outcome) -> RunOutcome:
    """An output beyond the bound at an output time before the stop, if any."""
    if not math.isfinite(bound):
        return outcome
    before = T < outcome.t_stop if not outcome.ok else np.ones(T.size, bool)
    over = np.any(np.abs(np.nan_to_num(Y, nan=0.0)) > bound, axis=0) & before
    if not np.any(over):
        return outcome
    k = int(np.argmax(over))
    i = int(np.argmax(np.abs(np.nan_to_num(Y[:, k], nan=0.0))))
    error = divergence_error(
        sig.name, sig.output_labels[i], float(Y[i, k]), float(T[k]), X[:, k], bound
    )
    return RunOutcome.from_error(error)
