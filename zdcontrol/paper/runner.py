"""Running the paper's scenarios: one controller per run, every run's outcome.

:func:`run_controller` simulates one controller of a
:class:`~zdcontrol.paper.FigureScenario` (through the toolbox's
:func:`~zdcontrol.analysis.study.run_loop`) and returns a :class:`Run`;
:data:`FIGURE_RUNS` maps each figure to the function making all the runs it
needs (no numbers, no wording: those are :mod:`~zdcontrol.paper.analysis`
and :mod:`~zdcontrol.paper.report`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Final

import numpy as np

from ..analysis.study import run_loop
from ..base.outcome import RunOutcome
from ..exceptions import DBZWarning, SingularityError
from ..sim.options import Method
from .scenarios import ControllerSpec, FigureScenario, feasible_variant

__all__ = ["BACKEND", "FIGURE_RUNS", "Run", "initial_states", "run_controller"]

#: The simulation backend of the reproduction.
BACKEND: Final = "auto"


@dataclass
class Run:
    """One simulated controller on one scenario.

    Made by :func:`run_controller`. Each parameter is kept as the attribute of
    the same name.

    Parameters
    ----------
    label : str
        What ran (for legends).
    time : numpy.ndarray
        Sample times up to where the run stopped.
    signals : dict of str to numpy.ndarray
        The loop's outputs ``y, yd, e, u, x1..x4`` at those times.
    outcome : RunOutcome
        How the run ended (``"ok"``, ``"diverged"``, ``"singular"`` or
        ``"solver failure"``) and when.
    seconds : float, default 0.0
        Wall time of the simulation.

    Examples
    --------
    >>> import numpy as np
    >>> from zdcontrol import RunOutcome
    >>> t = np.linspace(0, 2, 5)
    >>> run = Run("demo", t, {"e": np.exp(-t)}, RunOutcome("ok", 2.0))
    >>> run.status, run.t_stop
    ('ok', 2.0)
    >>> run.after(1.0)
    array([False, False,  True,  True,  True])
    >>> run.time[run.after(1.0, mask=run.signals["e"] < 0.25)]
    array([1.5, 2. ])
    """

    label: str
    time: np.ndarray
    signals: dict
    outcome: RunOutcome
    seconds: float = 0.0

    @property
    def status(self) -> str:
        """The outcome's status."""
        return self.outcome.status

    @property
    def t_stop(self) -> float:
        """The time the run stopped (the horizon when it ended ``"ok"``)."""
        return self.outcome.t_stop

    @property
    def message(self) -> str:
        """The outcome's message (empty for ``"ok"``)."""
        return self.outcome.message

    @property
    def details(self) -> dict:
        """``t``, ``value`` and ``x`` of a singularity, else empty."""
        exc = self.outcome.error
        if not isinstance(exc, SingularityError):
            return {}
        return {"t": exc.t, "value": exc.value, "x": np.asarray(exc.x).tolist()}

    def after(self, t0: float, mask=None) -> np.ndarray:
        """Indices of the samples with ``t >= t0`` (and ``mask``).

        Parameters
        ----------
        t0 : float
            Start time.
        mask : array_like of bool, optional
            Extra selection, one entry per sample.

        Returns
        -------
        numpy.ndarray of bool
        """
        sel = self.time >= t0
        return sel if mask is None else sel & np.asarray(mask, dtype=bool)


def run_controller(
    scenario: FigureScenario,
    spec: ControllerSpec,
    X0=None,
    horizon: float | None = None,
    label: str | None = None,
    loop=None,
    *,
    method: Method | None = None,
    rtol: float | None = None,
    atol: float | None = None,
) -> Run:
    """Simulate one controller of a scenario and record how the run ended.

    The run goes through :func:`~zdcontrol.analysis.study.run_loop` with the
    scenario's ``divergence_bound``: it stops as soon as a
    state or an output (``u`` included) exceeds the bound, and a
    :class:`~zdcontrol.SingularityError` or
    :class:`~zdcontrol.SimulationError` ends it too, recorded rather than
    raised, with the trajectory up to shortly before it.

    Parameters
    ----------
    scenario : FigureScenario
        The figure's scenario.
    spec : ControllerSpec
        The controller to run.
    X0 : dict or array_like, optional
        Initial state (default ``scenario.x0``).
    horizon : float, optional
        Final time (default ``scenario.horizon``).
    label : str, optional
        Legend label.
    loop : control.InterconnectedSystem, optional
        A loop already built for ``spec`` (reused across initial states).
    method : str, optional
        Integration method (default: the scenario's).
    rtol, atol : float, optional
        Tolerances (default: the scenario's).

    Returns
    -------
    Run

    Examples
    --------
    The ZD controller of Figure 3 over its first second:

    >>> from zdcontrol.paper import SCENARIOS
    >>> sc = SCENARIOS["figure3"]
    >>> run = run_controller(sc, sc.controllers[0], horizon=1.0)
    >>> run.label, run.status, run.t_stop, run.time.shape
    ('ZD', 'ok', 1.0, (101,))
    >>> sorted(run.signals)
    ['e', 'u', 'x1', 'x2', 'x3', 'x4', 'y', 'yd']

    A singularity ends the run instead of raising (Figure 6's ZD law divides
    by zero at its initial state's DBZ set ``x1 = x3``):

    >>> import warnings
    >>> sc6 = SCENARIOS["figure6"]
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     run = run_controller(sc6, sc6.controllers[0], X0={"x1": 0.0},
    ...                          horizon=1.0)
    >>> run.status, run.details["t"]
    ('singular', 0.0)
    """
    loop = loop if loop is not None else scenario.loop(spec)
    start = time.perf_counter()
    resp = run_loop(
        loop,
        scenario.timepts(horizon),
        X0=scenario.x0 if X0 is None else X0,
        divergence_bound=scenario.divergence_bound,
        backend=BACKEND,
        method=scenario.solver.method if method is None else method,
        rtol=scenario.solver.rtol if rtol is None else rtol,
        atol=scenario.solver.atol if atol is None else atol,
    )
    outputs = np.asarray(resp.outputs)
    return Run(
        label=label or spec.kind.upper(),
        time=np.asarray(resp.time),
        signals={name: outputs[i] for i, name in enumerate(loop.output_labels)},
        outcome=resp.outcome,
        seconds=time.perf_counter() - start,
    )


# -- the runs of each figure -------------------------------------------------

#: The tolerances of the residual-versus-tolerance sweep of Figures 3 and 5.
RTOL_SWEEP = ((1e-3, 1e-6), (1e-6, 1e-8), (1e-9, 1e-11))
#: The GD gains compared in Figures 3 and 5 (full mode only).
GD_ETA_SWEEP = (1e-6, 1e-5, 1e-4)


def linear_runs(scenario: FigureScenario, quick: bool) -> dict:
    """Figures 3 and 5: ZD, GD, ZD at three tolerances, GD at three gains."""
    zd_spec, gd_spec = scenario.controllers
    loop = scenario.loop(zd_spec)
    return {
        "zd": run_controller(scenario, zd_spec, label="ZD"),
        "gd": run_controller(scenario, gd_spec, label="GD"),
        "by_rtol": {
            f"{rtol:g}": run_controller(
                scenario, zd_spec, loop=loop, rtol=rtol, atol=atol
            )
            for rtol, atol in RTOL_SWEEP
        },
        "gd_by_eta": {}
        if quick
        else {
            f"{eta:g}": run_controller(
                scenario, ControllerSpec("gd", gd_spec.lambdas, eta)
            )
            for eta in GD_ETA_SWEEP
        },
    }


def initial_states(scenario: FigureScenario) -> list[dict]:
    """Figure 4's seeded random initial states (see its ``reasons["x0"]``).

    Parameters
    ----------
    scenario : FigureScenario
        Figure 4's scenario (``n_initial`` and ``seed``).

    Returns
    -------
    list of dict
        ``x1 ~ U(0, pi/2)``, ``x2 ~ U(-1, 1)``, ``x3 ~ U(-0.1, 0.1)``,
        ``x4 ~ U(-1, 1)``, drawn in that order per state.

    Examples
    --------
    >>> from zdcontrol.paper import SCENARIOS
    >>> states = initial_states(SCENARIOS["figure4"])
    >>> len(states), sorted(states[0])
    (24, ['x1', 'x2', 'x3', 'x4'])
    """
    rng = np.random.default_rng(scenario.seed)
    return [
        {
            "x1": float(rng.uniform(0.0, np.pi / 2)),
            "x2": float(rng.uniform(-1.0, 1.0)),
            "x3": float(rng.uniform(-0.1, 0.1)),
            "x4": float(rng.uniform(-1.0, 1.0)),
        }
        for _ in range(scenario.n_initial)
    ]


def figure4_runs(scenario: FigureScenario, quick: bool) -> dict:
    """Figure 4: every lambda from every initial state."""
    x0s = initial_states(scenario)
    runs = {}
    for spec in scenario.controllers:
        loop = scenario.loop(spec)
        runs[float(spec.lambdas)] = [
            run_controller(scenario, spec, X0=x0, loop=loop, label=f"x0 #{k}")
            for k, x0 in enumerate(x0s)
        ]
    return {"initial_states": x0s, "runs": runs}


#: Seed and number of Figure 6's extra initial states.
FIGURE6_SEED, FIGURE6_EXTRA = 6, 8


def figure6_runs(scenario: FigureScenario, quick: bool) -> dict:
    """Figure 6: ZD from the scenario's and from 8 seeded initial states."""
    spec = scenario.controllers[0]
    system = scenario.plant()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DBZWarning)
        ctrl = spec.build(system)
    loop = scenario.closed_loop(system, ctrl)
    run = run_controller(scenario, spec, loop=loop, label="ZD")
    rng = np.random.default_rng(FIGURE6_SEED)
    others = []
    for _ in range(FIGURE6_EXTRA):
        x0 = {"x1": float(rng.uniform(0.2, 0.8)), "x3": float(rng.uniform(-0.2, 0.2))}
        others.append((x0, run_controller(scenario, spec, X0=x0, loop=loop)))
    return {
        "zd": run,
        "design_warning": str(caught[0].message) if caught else None,
        "others": others,
    }


#: Tolerances ``(rtol, atol)`` of the BDF check of Figures 7 and 8: a second
#: method at a looser tolerance than the scenario's LSODA run (1e-8, 1e-10),
#: at a third of its cost; the divergence time agrees to 6 digits either way.
BDF_CHECK_TOLERANCES = (1e-6, 1e-8)


def zgd_runs(scenario: FigureScenario, quick: bool) -> dict:
    """Figures 7 and 8: ZGD, from rest, with BDF, over the eta sweep, variant."""
    spec = scenario.controllers[0]
    run = run_controller(scenario, spec, label=f"ZGD, eta = {spec.eta:g}")
    runs: dict = {
        "zgd": run,
        "rest": run_controller(scenario, spec, X0={}, horizon=2.0),
    }
    if not quick and run.status == "diverged":
        rtol, atol = BDF_CHECK_TOLERANCES
        runs["bdf"] = run_controller(scenario, spec, method="BDF", rtol=rtol, atol=atol)
    runs["sweep"] = {
        f"{eta:g}": run_controller(
            scenario, ControllerSpec(spec.kind, spec.lambdas, eta, spec.u0)
        )
        for eta in scenario.eta_sweep
    }
    variant = feasible_variant(scenario)
    runs["variant_scenario"] = variant
    runs["variant"] = run_controller(variant, spec, label="ZGD on the feasible variant")
    return runs


#: Figure key -> function making its runs ``(scenario, quick) -> dict``.
FIGURE_RUNS = {
    "figure3": linear_runs,
    "figure4": figure4_runs,
    "figure5": linear_runs,
    "figure6": figure6_runs,
    "figure7": zgd_runs,
    "figure8": zgd_runs,
}
