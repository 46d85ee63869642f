"""The wording of the comparison study: ``comparison.md``.

Turns the tables of :func:`~zdcontrol.paper.comparison.run_comparison`
into text: the flexible-joint study's report, its sampled-data section, the
notes of the linear designs and the two-link arm's section. Nothing here
simulates or measures (the reproduction's wording is in
:mod:`zdcontrol.paper.report`).
"""

from __future__ import annotations

import numpy as np

from ..analysis.study import markdown_table
from ..blocks.baselines import LQRDesign, PIDDesign
from .settings import ARM_ETA, ARM_LAMBDA, ARM_PID, ETA, LAMBDA

__all__ = ["arm_report", "comparison_report", "design_notes"]


def design_notes(controllers) -> list[str]:
    """One line per linear design (PID gains and margins, LQR gains and poles).

    Parameters
    ----------
    controllers : mapping of str to control.InputOutputSystem
        The study's controllers (ZD-family ones get no line).

    Returns
    -------
    list of str
    """
    notes = []
    for cname, ctrl in controllers.items():
        design = getattr(ctrl, "design", None)
        if isinstance(design, PIDDesign):
            notes.append(
                f"- {cname}: kp = {design.kp:.4g}, ki = {design.ki:.4g}, kd = "
                f"{design.kd:.4g}, tf = {design.tf:.3g} s; crossover "
                f"{design.gain_crossover:.3g} rad/s, phase margin "
                f"{design.phase_margin:.3g} deg, gain margin {design.gain_margin:.3g}"
            )
        elif isinstance(design, LQRDesign):
            gains = ", ".join(f"{k:.4g}" for k in np.ravel(design.K))
            slowest = float(np.max(design.poles.real))
            notes.append(
                f"- {cname}: K = [{gains}] (integral gain last), feed-forward "
                f"{design.feedforward}, slowest closed-loop pole real part "
                f"{slowest:.3g}"
            )
    return notes


def comparison_report(controllers, scenarios, table, steps, backend: str) -> str:
    """``comparison.md`` of the flexible-joint comparison study.

    Parameters
    ----------
    controllers : mapping of str to control.InputOutputSystem
        The controllers.
    scenarios : sequence of zdcontrol.Scenario
        The scenarios (one must be named ``step``).
    table, steps : pandas.DataFrame
        :func:`~zdcontrol.compare`'s and :func:`~zdcontrol.step_table`'s.
    backend : str
        The simulation backend.

    Returns
    -------
    str
    """
    step = next(s for s in scenarios if s.name == "step")
    lines = [
        "# Comparative tracking study",
        "",
        "Plant: flexible-joint manipulator (Table 1), output y1 = x1 + x3. "
        f"Controllers: ZD/ZGD/GD (lambda = {LAMBDA:g}, eta = {ETA:g}), PID and "
        "LQR designed on the linearization at the origin. The plant starts at "
        "rest in x = 0. Metrics over the whole run (iae, ise, itae, energy_u, "
        "peak_u) and after t_final/2 (max_error, rms_residual); settling_time "
        "to |e| <= 1e-3; u is the controller's command (before the saturation "
        f"block). Backend: {backend}.",
        "",
        "## Linear designs",
        "",
        *design_notes(controllers),
        "",
        *_scenarios_and_metrics(scenarios, table.drop(columns=["wall_time"])),
        f"## Step response ({step.step:g} rad smooth step)",
        "",
        markdown_table(steps),
        "",
        *_sampled_section(scenarios, table),
    ]
    return "\n".join(lines)


def _scenarios_and_metrics(scenarios, table) -> list[str]:
    """The ``Scenarios`` list and the ``Metrics`` table of a study's section."""
    return [
        "## Scenarios",
        "",
        *[f"- `{s.name}` ({s.t_final:g} s): {s.description}" for s in scenarios],
        "",
        "## Metrics",
        "",
        markdown_table(table),
        "",
    ]


# The columns of the sampled-data comparison in ``comparison.md``.
_SAMPLED_COLUMNS = ["controller", "scenario", "status", "max_error", "rms_residual"]


def _sampled_section(scenarios, table) -> list[str]:
    """The sampled-data rows next to the continuous row they vary."""
    digital = [s for s in scenarios if s.sampled]
    if not digital:
        return []
    names = [s.name for s in digital]
    # sampled_scenarios() varies path1 (same path, horizon and window).
    base = "path1" if "path1" in set(table.scenario) else None
    shown = [base, *names] if base else names
    controllers = table[table.scenario.isin(names)].controller.unique()
    rows = table[table.scenario.isin(shown) & table.controller.isin(controllers)]
    rows = rows.sort_values("controller", kind="stable")
    return [
        "## Sampled-data runs",
        "",
        "The controllers sampled at the scenario's period with the hold rule "
        "of zdcontrol.digital.sampled, the plant integrated between the "
        "samples under the held command (zdcontrol.digital.simulate_sampled), "
        "next to the continuous, full-state run of the same path"
        + (f" (`{base}`)" if base else "")
        + "; max_error and rms_residual after t_final/2.",
        "",
        markdown_table(rows[_SAMPLED_COLUMNS]),
        "",
    ]


# The columns of the arm table shown in ``comparison.md`` (the CSV has all).
_ARM_COLUMNS = [
    "controller",
    "scenario",
    "status",
    "max_error",
    "max_error[1]",
    "max_error[2]",
    "rms_residual",
    "iae",
    "peak_u",
    "energy_u",
]


def arm_report(controllers, scenarios, table) -> str:
    """The two-link arm section of ``comparison.md``.

    Parameters
    ----------
    controllers : mapping of str to control.InputOutputSystem
        The arm study's controllers.
    scenarios : sequence of zdcontrol.Scenario
        Its scenarios.
    table : pandas.DataFrame
        :func:`~zdcontrol.compare`'s table of the arm study.

    Returns
    -------
    str
    """
    kp, ki, kd = ARM_PID
    lines = [
        "# Two-link arm",
        "",
        "Plant: the planar two-link rigid arm (two_link_arm(), Spong-Hutchinson-"
        "Vidyasagar), outputs the joint angles q1, q2, inputs the torques tau1, "
        "tau2; it starts at rest in q = 0. Controllers: MIMO ZD (lambda = "
        f"{ARM_LAMBDA:g} for every joint and derivative: the computed-torque law), "
        f"MIMO ZGD (eta = {ARM_ETA:g}), one PID per joint (kp = {kp:g}, ki = "
        f"{ki:g}, kd = {kd:g}) and the MIMO LQR tracker linearized at the origin. "
        f"({', '.join(controllers)}). Per-joint columns "
        "max_error[i] are joint i's; max_error and rms_residual are the worst "
        "joint's, iae and energy_u the sums over the joints, peak_u the largest "
        "torque; arm_comparison.csv has every metric per joint.",
        "",
        *_scenarios_and_metrics(
            scenarios, table[[c for c in _ARM_COLUMNS if c in table.columns]]
        ),
    ]
    return "\n".join(lines)
