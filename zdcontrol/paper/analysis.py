"""Numbers and verdicts of the paper's figures, from their runs (no wording).

The feasibility helpers (:mod:`~zdcontrol.paper.feasibility`:
:func:`output_lower_bound`, ``y2 = x1^2 + x3^2`` cannot go below 0;
:func:`infeasible_intervals`, where a desired path goes below it), the
closed form of Theorem 2 (:func:`closed_form_error`), the
Theorem 3 bound from a simulated trajectory (:func:`theorem3`), and one
``analyse_*`` function per kind of figure, turning the runs of
:mod:`~zdcontrol.paper.runner` into a :class:`FigureAnalysis`: the measured
numbers (the ``measured`` entry of ``results.json``) and a verdict code.
:mod:`~zdcontrol.paper.report` puts them into words.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import control as ct
import numpy as np
import sympy as sp

from ..analysis.metrics import convergence_time, tracking_metrics
from ..base.docstrings import FIELDS, shared
from ..exceptions import DesignError
from ..model.affine import AffineSystem
from ..symbolic.iosys import TIME
from .feasibility import (
    feasibility,
    infeasible_intervals,
    output_lower_bound,
    path_function,
)
from .runner import BDF_CHECK_TOLERANCES, Run
from .scenarios import ControllerSpec, FigureScenario

__all__ = [
    "ANALYSES",
    "VERDICTS",
    "FigureAnalysis",
    "analyse_figure4",
    "analyse_figure6",
    "analyse_linear",
    "analyse_zgd",
    "closed_form_error",
    "feasibility",
    "infeasible_intervals",
    "output_lower_bound",
    "path_function",
    "run_metrics",
    "theorem3",
]

#: The verdict codes of a figure.
VERDICTS = ("reproduced", "better", "not reproduced")


@shared(fields=FIELDS)
@dataclass(frozen=True)
class FigureAnalysis:
    """The numbers and the verdict of one figure.

    %(fields)s
    measured : dict
        The measured numbers (JSON-ready apart from inf/nan).
    verdict : {"reproduced", "better", "not reproduced"}
        The verdict code.
    feasibility : dict, optional
        For the nonlinear output: ``output_lower_bound``,
        ``infeasible_intervals`` and ``infeasible_fraction``.
    variant : dict, optional
        Figures 7-8: ``measured`` and ``bound_holds`` of the feasible variant.
    facts : dict
        Further facts the wording needs but ``results.json`` does not hold
        (e.g. a failure's message).

    Examples
    --------
    >>> FigureAnalysis({"residual": 1e-9}, "better").verdict
    'better'
    """

    measured: dict
    verdict: str
    feasibility: dict | None = None
    variant: dict | None = None
    facts: dict = field(default_factory=dict)


def run_metrics(run: Run, t_transient: float, tol: float) -> dict:
    """The tracking metrics of a run that the report quotes.

    Parameters
    ----------
    run : Run
        A run with signals ``e`` and ``u``.
    t_transient : float
        Start of the steady-state window.
    tol : float
        Band of the convergence time.

    Returns
    -------
    dict
        ``max_residual_after_transient``, ``rms_residual_after_transient``,
        ``convergence_time`` (``inf``: never), ``iae``, ``peak_u``.

    Examples
    --------
    >>> import numpy as np
    >>> from zdcontrol import RunOutcome
    >>> t = np.linspace(0, 10, 10001)
    >>> run = Run("exp", t, {"e": np.exp(-t), "u": 0 * t}, RunOutcome("ok", 10.0))
    >>> m = run_metrics(run, 5.0, 1e-3)
    >>> round(float(m["max_residual_after_transient"] / np.exp(-5)), 6)
    1.0
    >>> round(m["convergence_time"], 2)  # ln(1000)
    6.91
    """
    resp = ct.TimeResponseData(
        run.time,
        np.vstack([run.signals["e"], run.signals["u"]]),
        output_labels=["e", "u"],
        issiso=False,
    )
    m = tracking_metrics(resp, t_transient, tol)
    return {
        "max_residual_after_transient": m.max_error,
        "rms_residual_after_transient": m.rms_residual,
        "convergence_time": m.settling_time,
        "iae": m.iae,
        "peak_u": m.peak_u,
    }


def _max_after(run: Run, t0: float) -> float:
    return float(np.max(np.abs(run.signals["e"][run.after(t0)])))


# -- Figures 3 and 5: ZD vs GD on the linear output ----------------------------


def analyse_linear(scenario: FigureScenario, runs: dict) -> FigureAnalysis:
    """Figures 3 and 5: ZD's residual and settling time against GD's.

    The verdict is ``"reproduced"`` when ZD's residual after the transient is
    at most 1e-5 (the paper's "about 1e-5") and GD settles later with an
    error more than 100 times larger; ``"better"`` when, in addition, the
    residual is below 1e-6.

    Parameters
    ----------
    scenario : FigureScenario
        Figure 3's or 5's scenario.
    runs : dict
        From :func:`~zdcontrol.paper.runner.linear_runs`.

    Returns
    -------
    FigureAnalysis
    """
    mz = run_metrics(runs["zd"], scenario.t_transient, scenario.tol)
    mg = run_metrics(runs["gd"], scenario.t_transient, scenario.tol)
    by_rtol = {
        k: _max_after(r, scenario.t_transient) for k, r in runs["by_rtol"].items()
    }
    eta_gd = {
        k: _max_after(r, scenario.t_transient) for k, r in runs["gd_by_eta"].items()
    }
    residual = mz["max_residual_after_transient"]
    gd_slower = mg["convergence_time"] > mz["convergence_time"] and (
        mg["max_residual_after_transient"] > 100 * residual
    )
    if residual <= 1e-5 and gd_slower:
        verdict = "better" if residual < 1e-6 else "reproduced"
    else:
        verdict = "not reproduced"
    measured = {
        "zd": mz,
        "gd": mg,
        "zd_residual_by_rtol": by_rtol,
        "gd_residual_by_eta": eta_gd,
        "gd_slower_than_zd": bool(gd_slower),
    }
    return FigureAnalysis(measured, verdict)


# -- Figure 4: convergence time vs lambda ------------------------------------


@functools.lru_cache(maxsize=16)
def _error_derivatives(system: AffineSystem, path: str) -> tuple:
    """The plant's states, ``L_f^k h`` (numeric) and ``yd^{(k)}(0)``, ``k < r``."""
    r = system.relative_degree().degree
    _, expr = path_function(path)
    lie = [system.numeric(system.lie_f(k)) for k in range(r)]
    return (
        tuple(system.states),
        tuple(lie),
        tuple(float(sp.diff(expr, TIME, k).subs(TIME, 0)) for k in range(r)),
    )


def closed_form_error(scenario: FigureScenario, lam: float, x0: dict):
    """Theorem 2: ``e(t) = exp(-lam t) p(t)`` with ``p`` a polynomial.

    With ``r`` equal roots ``-lam`` (``r`` the relative degree),
    ``D^r (exp(lam t) e) = 0``; the coefficients follow from
    ``e^{(k)}(0) = L_f^k h(x0) - yd^{(k)}(0)`` (``L_G L_f^k h = 0`` for
    ``k < r - 1``).

    Parameters
    ----------
    scenario : FigureScenario
        The scenario (plant output and path).
    lam : float
        The common lambda.
    x0 : dict
        Initial state by name (missing states are 0).

    Returns
    -------
    function
        ``e(t)`` on arrays.

    Examples
    --------
    From rest on ``y1d,s1``, ``e(0) = -yd(0) = -pi/4``:

    >>> from zdcontrol.paper import SCENARIOS
    >>> e = closed_form_error(SCENARIOS["figure3"], 10.0, {})
    >>> round(float(e(0.0)), 6), bool(abs(e(5.0)) < 1e-15)
    (-0.785398, True)
    """
    states, lie, path0 = _error_derivatives(scenario.plant(), scenario.path)
    r = len(lie)
    values = {s: x0.get(s.name, 0.0) for s in states}
    d = [float(lie[k].subs(values)) - path0[k] for k in range(r)]
    p = [
        sum(math.comb(k, j) * lam ** (k - j) * d[j] for j in range(k + 1))
        for k in range(r)
    ]
    coeffs = [p[k] / math.factorial(k) for k in range(r)]

    def e(t):
        t = np.asarray(t, dtype=float)
        return np.exp(-lam * t) * sum(c * t**k for k, c in enumerate(coeffs))

    return e


def analyse_figure4(scenario: FigureScenario, runs: dict) -> FigureAnalysis:
    """Figure 4: convergence times per lambda, measured and of Theorem 2.

    ``"reproduced"`` when the larger lambda has the smaller median time.

    Parameters
    ----------
    scenario : FigureScenario
        Figure 4's scenario.
    runs : dict
        From :func:`~zdcontrol.paper.runner.figure4_runs`.

    Returns
    -------
    FigureAnalysis
    """
    x0s = runs["initial_states"]
    per_lambda = {}
    for lam, lam_runs in runs["runs"].items():
        measured, predicted = [], []
        for run, x0 in zip(lam_runs, x0s, strict=True):
            measured.append(convergence_time(run.time, run.signals["e"], scenario.tol))
            exact = closed_form_error(scenario, lam, x0)(run.time)
            predicted.append(convergence_time(run.time, exact, scenario.tol))
        m = np.array(measured)
        per_lambda[f"{lam:g}"] = {
            "convergence_times": m.tolist(),
            "median": float(np.median(m)),
            "mean": float(np.mean(m)),
            "min": float(np.min(m)),
            "max": float(np.max(m)),
            "closed_form_median": float(np.median(predicted)),
            "max_abs_difference_to_closed_form": float(
                np.max(np.abs(m - np.array(predicted)))
            ),
        }
    lo, hi = (f"{v:g}" for v in scenario.lambda_values)
    faster = sum(
        a < b
        for a, b in zip(
            per_lambda[hi]["convergence_times"],
            per_lambda[lo]["convergence_times"],
            strict=True,
        )
    )
    ok = per_lambda[hi]["median"] < per_lambda[lo]["median"]
    numbers = {
        "n_initial": len(x0s),
        "initial_states": x0s,
        "per_lambda": per_lambda,
        "faster_runs": int(faster),
    }
    return FigureAnalysis(numbers, "reproduced" if ok else "not reproduced")


# -- Figures 6-8: the nonlinear output ---------------------------------------


def _feasible_mask(run: Run, feas: dict) -> np.ndarray:
    mask = np.ones(run.time.size, dtype=bool)
    for a, b in feas["infeasible_intervals"]:
        mask &= ~((run.time > a) & (run.time < b))
    return mask


def analyse_figure6(scenario: FigureScenario, runs: dict) -> FigureAnalysis:
    """Figure 6: where and why the ZD run on the nonlinear output ends.

    ``"reproduced"`` when the run did not end ``"ok"`` (the paper reports
    that ZD fails).

    Parameters
    ----------
    scenario : FigureScenario
        Figure 6's scenario.
    runs : dict
        From :func:`~zdcontrol.paper.runner.figure6_runs`.

    Returns
    -------
    FigureAnalysis
    """
    run = runs["zd"]
    rd = scenario.plant().relative_degree()
    feas = feasibility(scenario)
    first = feas["infeasible_intervals"][0] if feas["infeasible_intervals"] else None
    others = [
        {"x0": x0, "status": other.status, "t_stop": other.t_stop}
        for x0, other in runs["others"]
    ]
    details = run.details
    x = details.get("x")
    t_s = details.get("t", run.t_stop)
    fun, _ = path_function(scenario.path)
    after_1s = run.after(1.0)
    measured = {
        "status": run.status,
        "t_stop": run.t_stop,
        "decoupling_term": str(rd.decoupling),
        "case": rd.case,
        "dbz_set": [str(eq) for eq in rd.dbz_set or []],
        "design_warning": runs["design_warning"],
        "singularity": details,
        "x1_minus_x3_at_stop": (x[0] - x[2]) if x else None,
        "yd_at_stop": float(fun(t_s)),
        "first_infeasible_interval": first,
        "other_initial_states": others,
        "peak_u_before_stop": float(np.max(np.abs(run.signals["u"]))),
        "max_abs_error_before_stop_after_1s": float(
            np.max(np.abs(run.signals["e"][after_1s]))
        )
        if after_1s.any()
        else None,
    }
    verdict = "not reproduced" if run.outcome.ok else "reproduced"
    facts = {"message": run.message, "t_failure": t_s}
    return FigureAnalysis(measured, verdict, feasibility=feas, facts=facts)


def _zgd_numbers(run: Run, scenario: FigureScenario, feas: dict) -> dict:
    mask = run.after(scenario.t_transient, _feasible_mask(run, feas))
    e, yd = run.signals["e"], run.signals["yd"]
    level = feas["output_lower_bound"] or 0.0
    infeasible = run.after(0.0, ~_feasible_mask(run, feas))
    return {
        "status": run.status,
        "t_stop": run.t_stop,
        "max_residual_feasible_after_transient": (
            float(np.max(np.abs(e[mask]))) if mask.any() else None
        ),
        "feasible_samples_after_transient": int(mask.sum()),
        "max_excess_over_unavoidable_error_on_infeasible_part": (
            float(np.max(np.abs(e[infeasible]) - (level - yd[infeasible])))
            if infeasible.any()
            else None
        ),
        "peak_u": float(np.max(np.abs(run.signals["u"]))) if run.time.size else None,
        "min_abs_x1_minus_x3": float(
            np.min(np.abs(run.signals["x1"] - run.signals["x3"]))
        )
        if run.time.size
        else None,
    }


def theorem3(run: Run, scenario: FigureScenario, spec: ControllerSpec) -> dict:
    """Theorem 3's bound (corrected factor) from the simulated alpha, beta, gamma.

    ``a(x) = k (x1 - x3)`` with ``k`` from the derived decoupling term;
    ``alpha = min (x1 - x3)^2``, ``beta = max |x1 - x3|`` and
    ``gamma = max |du/dt|`` after the transient; the bound is
    ``gamma beta / (eta |k| alpha lambda1 lambda2)``.

    Parameters
    ----------
    run : Run
        A ZGD run on a feasible path.
    scenario : FigureScenario
        Its scenario.
    spec : ControllerSpec
        The ZGD controller.

    Returns
    -------
    dict
        The constants, the bound (also from the corrected and the printed
        formulas), the measured maximal error and ``bound_holds``.
    """
    system = scenario.plant()
    ctrl = spec.build(system)
    ref = scenario.reference(ctrl.design.degree)
    x1, x3 = system.states[0], system.states[2]
    k = float(sp.simplify(system.numeric(ctrl.design.decoupling) / (x1 - x3)))
    sel = run.after(scenario.t_transient)
    t = run.time[sel]
    states = np.vstack([run.signals[f"x{i}"][sel] for i in range(1, 5)])
    u = run.signals["u"][sel]
    udot = np.array(
        [
            float(
                ctrl.dynamics(
                    ti, [ui], np.concatenate([xi, np.ravel(ref.output(ti, [], []))])
                )[0]
            )
            for ti, ui, xi in zip(t, u, states.T, strict=True)
        ]
    )
    diff = states[0] - states[2]
    alpha = float(np.min(diff**2))
    beta = float(np.max(np.abs(diff)))
    gamma = float(np.max(np.abs(udot)))
    lam = ctrl.design.lambdas
    params = system.param_values
    if spec.eta is None:
        raise DesignError("Theorem 3 needs the ZGD gain eta; give spec.eta")
    eta = float(spec.eta)
    bound = gamma * beta / (eta * abs(k) * alpha * lam[0] * lam[1])
    printed_form = (
        params["R_m"]
        * params["J_h"]
        * gamma
        * beta
        / (2 * eta * params["K_m"] * params["K_g"] * alpha * lam[0] * lam[1])
    )
    measured = float(np.max(np.abs(run.signals["e"][sel])))
    return {
        "decoupling_coefficient": k,
        "alpha_min_x1_minus_x3_squared": alpha,
        "beta_max_abs_x1_minus_x3": beta,
        "gamma_max_abs_du_dt": gamma,
        "bound": bound,
        "bound_from_corrected_formula": printed_form,
        "bound_as_printed": 2 * printed_form,
        "max_abs_error_after_transient": measured,
        "bound_holds": bool(measured <= bound),
    }


#: Largest feasible residual (after the transient) counted as the paper's
#: "about 1e-4" in Figures 7-8.
ZGD_RESIDUAL_CLAIM = 3e-4


def analyse_zgd(scenario: FigureScenario, runs: dict) -> FigureAnalysis:
    """Figures 7 and 8: the ZGD run on the paper's path and on its variant.

    ``"reproduced"`` when the run ends ``"ok"`` with a residual on the
    feasible part after the transient of at most :data:`ZGD_RESIDUAL_CLAIM`.

    Parameters
    ----------
    scenario : FigureScenario
        Figure 7's or 8's scenario.
    runs : dict
        From :func:`~zdcontrol.paper.runner.zgd_runs`.

    Returns
    -------
    FigureAnalysis
    """
    spec = scenario.controllers[0]
    feas = feasibility(scenario)
    run, rest = runs["zgd"], runs["rest"]
    numbers = _zgd_numbers(run, scenario, feas)
    numbers["from_rest_max_abs_u"] = float(np.max(np.abs(rest.signals["u"])))
    numbers["from_rest_max_abs_x"] = float(
        max(np.max(np.abs(rest.signals[f"x{i}"])) for i in range(1, 5))
    )
    if "bdf" in runs:
        numbers["bdf_check"] = {
            "status": runs["bdf"].status,
            "t_stop": runs["bdf"].t_stop,
            "rtol": BDF_CHECK_TOLERANCES[0],
            "atol": BDF_CHECK_TOLERANCES[1],
        }
    sweep = {k: _zgd_numbers(r, scenario, feas) for k, r in runs["sweep"].items()}
    variant, vrun = runs["variant_scenario"], runs["variant"]
    vnum = run_metrics(vrun, variant.t_transient, variant.tol)
    vnum["status"] = vrun.status
    vnum["theorem3"] = theorem3(vrun, variant, spec) if vrun.outcome.ok else {}
    res = numbers["max_residual_feasible_after_transient"]
    good = run.outcome.ok and res is not None and res <= ZGD_RESIDUAL_CLAIM
    return FigureAnalysis(
        {"zgd": numbers, "eta_sweep": sweep},
        "reproduced" if good else "not reproduced",
        feasibility=feas,
        variant={
            "path": variant.path,
            "measured": vnum,
            "bound_holds": bool(vnum["theorem3"].get("bound_holds")),
        },
    )


#: Figure key -> function ``(scenario, runs) -> FigureAnalysis``.
ANALYSES = {
    "figure3": analyse_linear,
    "figure4": analyse_figure4,
    "figure5": analyse_linear,
    "figure6": analyse_figure6,
    "figure7": analyse_zgd,
    "figure8": analyse_zgd,
}
