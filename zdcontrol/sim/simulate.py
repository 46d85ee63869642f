"""One entry point to simulate a loop: :func:`simulate`.

Every response carries how the run ended and how it was computed in two
attributes documented here, whatever the backend:

- ``resp.outcome``: a :class:`~zdcontrol.RunOutcome` (``status`` "ok",
  "diverged", "singular" or "solver failure", ``t_stop``, ``message``,
  ``error``);
- ``resp.info``: a :class:`RunInfo` (``backend`` that ran, ``compile_time``,
  ``integration_time``, ``method``).

A call goes through the one run path: its arguments are checked once by the
run plan (:mod:`zdcontrol.sim.plan`), the backend is chosen in one place
(:mod:`zdcontrol.sim.backends.choice`), the run executed
(:mod:`zdcontrol.sim.execute`) and its response built by the one builder
(:mod:`zdcontrol.sim.response`), as for every other entry point.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import control as ct
import numpy as np

from .backends.choice import choose
from .execute import chunks, execute
from .options import MAX_STEPS, Method
from .plan import BACKENDS, plan_call
from .response import OnFailure, deliver, responses
from .signature import signature_of, state_vector

__all__ = ["BACKENDS", "Backend", "initial_state", "simulate"]

Backend = Literal["auto", "python", "numba", "control", "compiled"]


def initial_state(loop: ct.InputOutputSystem, X0=None) -> np.ndarray:
    """Build a loop's initial state vector from a dict of names.

    Parameters
    ----------
    loop : control.InputOutputSystem
        The (interconnected) system.
    X0 : dict, pandas.Series, array_like or None
        ``None``: every block's default (``x0`` attribute when it has one,
        else 0). A dict (or a Series labelled by state names) maps state
        names to values: full loop names (``plant_x1``) or, when
        unambiguous, the block's own names (``x1``, ``u``); missing states
        take their default; a state given twice (``x1`` and ``plant_x1``)
        is refused. Else a 1-D vector with one real number per state.

    Returns
    -------
    numpy.ndarray
        One float per state of ``loop``, in ``loop.state_labels``' order.

    Raises
    ------
    ArgumentError
        For a state name that is unknown, ambiguous or repeated, a vector of
        the wrong shape, or a NaN/inf value.
    ArgumentTypeError
        For values that are not real numbers (booleans included), or a loop
        that is not a python-control system.

    Examples
    --------
    The ZGD controller's state ``u`` starts at its ``u0``:

    >>> import zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> ctrl = zd.zgd_controller(plant, 10, eta=1e-5, u0=0.5)
    >>> loop = zd.closed_loop(plant, ctrl, zd.reference("sin(t)", 4))
    >>> loop.state_labels
    ['plant_x1', 'plant_x2', 'plant_x3', 'plant_x4', 'zgd_u']
    >>> initial_state(loop)
    array([0. , 0. , 0. , 0. , 0.5])
    >>> initial_state(loop, {"x1": 0.1, "zgd_u": 0.0})
    array([0.1, 0. , 0. , 0. , 0. ])
    >>> initial_state(loop, {"x9": 1.0})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.ArgumentError: unknown state 'x9' in the initial state; ...
    """
    return state_vector(signature_of(loop), X0)


def simulate(
    loop: ct.InputOutputSystem,
    timepts,
    inputs=0,
    initial_state=None,
    params: Mapping[str, float] | None = None,
    *,
    X0=None,
    backend: Backend = "auto",
    method: Method = "LSODA",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    solver_kwargs: Mapping[str, float] | None = None,
    divergence_bound: float | None = None,
    max_steps: int = MAX_STEPS,
    on_failure: OnFailure = "raise",
) -> ct.TimeResponseData:
    """Simulate a loop and return python-control's time response.

    The argument order is that of :func:`control.input_output_response`
    (``timepts``, ``inputs``, ``initial_state``, ``params``), and ``X0`` is
    accepted as an alias of ``initial_state``.

    Parameters
    ----------
    loop : control.InputOutputSystem
        Typically the result of :func:`~zdcontrol.closed_loop`, or any
        interconnection of zdcontrol and python-control blocks.
    timepts : array_like
        Strictly increasing finite times; the response is sampled there (the
        solver's own steps are adaptive).
    inputs : float, array_like or dict, default 0
        Loop inputs (``d``, ``n[i]``...): a constant, one constant per
        input, an ``(ninputs, len(timepts))`` array, or a dict of input name
        to a constant, an array over ``timepts`` or a callable of
        ``timepts``. Linear interpolation between samples.
    initial_state : dict, array_like or None, optional
        Initial state; see :func:`initial_state`.
    params : mapping, optional
        Parameter values by name (plant parameters...); unknown names are
        refused on every backend.
    X0 : dict, array_like or None, optional
        Alias of ``initial_state`` (give one of them).
    backend : {"auto", "python", "numba", "control", "compiled"}, default "auto"
        How the loop's right-hand side is evaluated. ``"control"``:
        python-control's own evaluation of the interconnected blocks (what
        :func:`control.input_output_response` integrates, the same steps and
        samples), for scipy's methods. ``"python"``: the loop fused into one
        generated Python module with its analytic Jacobian
        (:class:`~zdcontrol.CompiledLoop`; no compilation latency).
        ``"numba"``: the same code compiled by numba (several times faster per
        run; the first compilation of a loop takes seconds, later processes
        load it from the disk cache). ``"python"`` and ``"numba"`` give the
        same numbers to the last bit (:mod:`zdcontrol.sim.codegen`).
        ``"compiled"``: ``"numba"`` when numba is installed, else
        ``"python"``. ``"auto"``: ``"numba"`` when numba is installed and
        either its machine code for this loop is already compiled (this
        process or the disk cache) or this loop has been run
        :data:`~zdcontrol.sim.cache.AUTO_NUMBA_RUNS` times in this process;
        otherwise ``"python"``. The fused backends fall back to
        ``"control"``, with one :class:`~zdcontrol.FallbackWarning` naming
        the block, for a loop holding a block they cannot fuse.
    method : str, default "LSODA"
        The integrator, the same on every entry point
        (:data:`~zdcontrol.sim.options.METHODS`): scipy's ``"LSODA"``,
        ``"RK45"``, ``"RK23"``, ``"DOP853"``, ``"Radau"``, ``"BDF"`` (the
        fused backends run ``"LSODA"`` in ODEPACK through
        :func:`scipy.integrate.odeint`, which switches to BDF with the
        analytic Jacobian on stiff stretches, and give the implicit methods
        that Jacobian); the batch kernels of the fused backends ``"adams"``
        (variable-order Adams) and ``"dopri5"`` (Dormand–Prince 5(4)); and
        ``"auto"``: Adams, LSODA where Adams finds the loop stiff. The default
        is ``"LSODA"``, python-control's habit and the method of the paper's
        reproduction: one robust method for stiff and non-stiff loops.
    rtol, atol : float
        Solver tolerances (finite, > 0).
    solver_kwargs : dict, optional
        Step-size options: ``max_step`` (may be inf), ``min_step``,
        ``first_step`` (positive).
    divergence_bound : float, optional
        Stop the run as diverged (:class:`~zdcontrol.DivergenceError`) when
        a state exceeds it in magnitude (its crossing located on the
        solver's interpolant, as an event) or an output does at a sample
        time.
    max_steps : int, default 100000
        The step limit of the whole run, on every backend and method: a run
        that needs more stops as a solver failure instead of running on (a
        horizon far too long for the loop's time scale, or a stiff loop on
        an explicit method). ODEPACK's own limit bounds one sample interval:
        the fused LSODA integrates the interval in which the run passes the
        limit again from its sample with the steps left, and stops there.
    on_failure : {"raise", "return"}, default "raise"
        On a failed run, raise its error, or return the response truncated
        to the samples before the failure, with ``resp.outcome`` saying what
        happened.

    Returns
    -------
    control.TimeResponseData
        With the loop's signal labels, and ``resp.outcome`` (a
        :class:`~zdcontrol.RunOutcome`: ``status``, ``t_stop``, ``message``,
        ``error``) and ``resp.info`` (a :class:`~zdcontrol.RunInfo`:
        ``backend``, ``compile_time``, ``integration_time``, ``method``).

    Raises
    ------
    SingularityError
        If a controller reaches a point where its law divides by zero; the
        exception carries ``t`` and ``x``.
    DivergenceError
        If a state or output exceeds ``divergence_bound``.
    SimulationError
        If the solver fails or a value becomes non-finite; with the time and
        state where it happened.
    ArgumentError, ArgumentTypeError
        For bad arguments (names, shapes, NaN/inf/complex values, unknown
        options); a misspelled keyword is Python's ``TypeError``.
    ModelError
        For an algebraic loop, or a kernel method (``"adams"``,
        ``"dopri5"``) on a loop that cannot be fused.

    See Also
    --------
    simulate_many : Many initial states or parameter sets of one loop.
    initial_state : The loop's initial state from names.
    compile_loop : The fused backend's compiled loop, reusable.
    run_loop : A run that records its outcome instead of raising.

    Examples
    --------
    >>> import numpy as np, zdcontrol as zd
    >>> plant = zd.plants.flexible_joint()
    >>> loop = zd.closed_loop(plant, zd.zd_controller(plant, 10),
    ...                       zd.reference("pi*sin(t)/4 + pi/4", 4))
    >>> resp = zd.simulate(loop, np.linspace(0, 5, 501))
    >>> bool(abs(resp.outputs[2, -1]) < 1e-6), resp.outcome.status
    (True, 'ok')
    >>> resp.info.backend in ("python", "numba")
    True
    """
    plan = plan_call(loop, timepts, locals())
    chosen, plan, spent = choose(plan, loop, stacklevel=2)
    [runs] = execute(chosen, chunks(plan, 1))
    return deliver(
        responses(plan.signature, runs, plan.params, spent), plan.on_failure
    )[0]
