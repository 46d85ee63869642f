"""The comparison studies behind ``zdcontrol compare``.

The flexible-joint study's choices (:data:`LAMBDA`, :data:`ETA`,
:func:`default_controllers`, :func:`default_scenarios`), the two-link arm's
(:data:`ARM_LAMBDA`, :data:`ARM_ETA`, :data:`ARM_PID`,
:func:`arm_controllers`, :func:`arm_scenarios`) and :func:`run_comparison`,
which runs both with the toolbox's :func:`~zdcontrol.compare` and writes the
tables, the plots and the Markdown report (worded in
:mod:`zdcontrol.paper.comparison_report`).
"""

from __future__ import annotations

import dataclasses
import os
from typing import Literal

import control as ct
import numpy as np

from ..analysis.study import Scenario, compare, step_table
from ..base.files import OutputDirectory
from ..blocks.baselines import (
    decentralized_pid,
    lqr_tracker,
    mimo_lqr_tracker,
    pid_controller,
)
from ..blocks.controllers import gd_controller, zd_controller, zgd_controller
from ..blocks.robust import regularized_zd_controller, zg_controller
from ..model.affine import AffineSystem
from ..plants import flexible_joint, two_link_arm
from .comparison_report import arm_report, comparison_report
from .output import prepare_out
from .settings import (
    ARM_ETA,
    ARM_LAMBDA,
    ARM_PID,
    ENCODER_COUNTS,
    ETA,
    LAMBDA,
    SAMPLE_TIME,
    SAMPLED_CONTROLLERS,
)

__all__ = [
    "ARM_ETA",
    "ARM_LAMBDA",
    "ARM_PID",
    "ENCODER_COUNTS",
    "ETA",
    "LAMBDA",
    "SAMPLED_CONTROLLERS",
    "SAMPLE_TIME",
    "arm_controllers",
    "arm_scenarios",
    "comparison_files",
    "default_controllers",
    "default_scenarios",
    "run_arm_comparison",
    "run_comparison",
    "sampled_scenarios",
]


def default_controllers(
    plant: AffineSystem | None = None, lam: float = LAMBDA, eta: float = ETA
) -> dict[str, ct.InputOutputSystem]:
    """The nine controllers of the default study, designed on ``plant``.

    ZD, ZGD and GD with all ``lambda_i = lam`` (for the flexible joint's
    ``y1`` the ZD error poles are then at ``-lam``), ZGD/GD with gain
    ``eta`` (``eta a^2`` is the rate at which ``u`` follows the ZD law; with
    ``a = 26833`` and ``eta = 1e-5`` that is about 7200/s); the robust ZD
    family (:mod:`zdcontrol.blocks.robust`): integral-enhanced ZD (``IZD``, one more
    lambda for the integral of the error), finite-time ZD with the
    sign-bi-power activation (``FTZD``), the ZG switching law (``ZG``, ZD
    away from the DBZ set, ZGD near it, blended over ``|a| < delta = 1``)
    and the regularized ZD law (``RZD``, ``epsilon = 1e3``, negligible next to
    ``a^2 = 7.2e8``); and the PID and LQR baselines with their documented
    defaults (:func:`pid_controller`, :func:`lqr_tracker`) on the
    linearization at the origin.

    Parameters
    ----------
    plant : AffineSystem, optional
        Design model (default: the flexible joint with ``y1 = x1 + x3``).
    lam : float, default 10.0
        ZD design parameter.
    eta : float, default 1e-5
        ZGD/GD gain.

    Returns
    -------
    dict of str to control.InputOutputSystem
        Keys ``ZD, ZGD, GD, IZD, FTZD, ZG, RZD, PID, LQR``.

    Examples
    --------
    >>> controllers = default_controllers()
    >>> list(controllers)
    ['ZD', 'ZGD', 'GD', 'IZD', 'FTZD', 'ZG', 'RZD', 'PID', 'LQR']
    >>> {c.output_labels[0] for c in controllers.values()}
    {'u'}
    >>> controllers["PID"].input_labels, controllers["ZGD"].x0
    (['e'], {'u': 0.0})
    """
    plant = flexible_joint() if plant is None else plant
    return {
        "ZD": zd_controller(plant, lam),
        "ZGD": zgd_controller(plant, lam, eta=eta),
        "GD": gd_controller(plant, lam, eta=eta),
        "IZD": zd_controller(plant, lam, integral=True, name="izd"),
        "FTZD": zd_controller(plant, lam, activation="sign-bi-power", name="ftzd"),
        "ZG": zg_controller(plant, lam, eta=eta, delta=1.0),
        "RZD": regularized_zd_controller(plant, lam, epsilon=1e3),
        "PID": pid_controller(plant),
        "LQR": lqr_tracker(plant),
    }


def default_scenarios(quick: bool = False) -> list[Scenario]:
    """The scenarios of the default study of the flexible joint (``y1``).

    ``path1`` and ``path2`` are the paper's two linear-output paths; ``step``
    a smooth step of 0.5 rad (prefilter pole at 4 rad/s, 10-90 % rise of about
    1.3 s); ``mismatch`` is ``path1`` on a plant with
    ``J_l`` 20 % larger and ``K_s`` 20 % smaller than the design model;
    ``noise`` adds white noise of standard deviation 1e-3 (rad, rad/s) to the
    measurements; ``disturbance`` a 0.5 V step at the plant input from a
    quarter of the horizon (so that the steady-state window, the second half,
    measures the error after the step's transient); ``saturation`` limits the
    input to 1.5 V (the gravity load alone needs up to about 1.15 V at
    ``y = pi/2``).

    Parameters
    ----------
    quick : bool, default False
        Horizons of 6 s instead of 20 s (for smoke runs and tests).

    Returns
    -------
    list of Scenario
        The seven flexible-joint scenarios, in the order above.

    Examples
    --------
    >>> [sc.name for sc in default_scenarios()]
    ['path1', 'path2', 'step', 'mismatch', 'noise', 'disturbance', 'saturation']
    >>> {sc.t_final for sc in default_scenarios(quick=True)}
    {6.0}
    """
    T = 6.0 if quick else 20.0
    p1 = "pi*sin(t)/4 + pi/4"
    mismatch = {"J_l": 0.0059 * 1.2, "K_s": 1.61 * 0.8}
    return [
        Scenario("path1", p1, T, description="paper path y1d = pi sin(t)/4 + pi/4"),
        Scenario(
            "path2",
            "sin(t)*exp(-t/20)",
            T,
            description="paper path y1d = sin(t) exp(-t/20)",
        ),
        Scenario(
            "step",
            step=0.5,
            step_rate=4.0,
            t_final=T,
            description="smooth step of 0.5 rad, prefilter (4/(s+4))^5",
        ),
        Scenario(
            "mismatch",
            p1,
            T,
            plant_params=mismatch,
            description="path1, plant J_l +20 %, K_s -20 %",
        ),
        Scenario(
            "noise", p1, T, noise_std=1e-3, description="path1, measurement noise 1e-3"
        ),
        Scenario(
            "disturbance",
            p1,
            T,
            disturbance=0.5,
            disturbance_time=T / 4,
            description="path1, 0.5 V input step at a quarter of the horizon",
        ),
        Scenario(
            "saturation", p1, T, saturation=1.5, description="path1, |u| <= 1.5 V"
        ),
    ]


def sampled_scenarios(base: Scenario) -> list[Scenario]:
    """The sampled-data variants of a continuous scenario (usually ``path1``).

    ``sampled``: the controller sampled at 1 kHz (:data:`SAMPLE_TIME`) with a
    zero-order hold, reading the full plant state at the samples;
    ``encoders``: the same, but only the angles ``x1``, ``x3`` are measured,
    by encoders of 4096 counts per revolution (:data:`ENCODER_COUNTS`) plus
    Gaussian noise of 1e-4 rad, and an extended observer
    (:func:`~zdcontrol.digital.extended_observer`) gives the velocities.
    Both keep ``base``'s path, horizon and metric window, so their rows
    compare with ``base``'s continuous, full-state row.

    Parameters
    ----------
    base : Scenario
        A continuous scenario of the flexible joint.

    Returns
    -------
    list of Scenario

    Examples
    --------
    >>> base = default_scenarios(quick=True)[0]
    >>> [(s.name, s.sample_time, s.measured) for s in sampled_scenarios(base)]
    [('sampled', 0.001, None), ('encoders', 0.001, ('x1', 'x3'))]
    """
    khz = 1e-3 / SAMPLE_TIME
    return [
        dataclasses.replace(
            base,
            name="sampled",
            sample_time=SAMPLE_TIME,
            description=f"{base.name} at {khz:g} kHz, zero-order hold, full state",
        ),
        dataclasses.replace(
            base,
            name="encoders",
            sample_time=SAMPLE_TIME,
            encoder_counts=ENCODER_COUNTS,
            measured=("x1", "x3"),
            observer=True,
            noise_std=1e-4,
            description=(
                f"{base.name} at {khz:g} kHz, zero-order hold, angles x1, x3 only "
                f"({ENCODER_COUNTS} counts/rev, noise 1e-4 rad), extended observer"
            ),
        ),
    ]


def arm_controllers(
    plant: AffineSystem | None = None,
    lam: float = ARM_LAMBDA,
    eta: float = ARM_ETA,
    pid: tuple[float, float, float] = ARM_PID,
    lqr_q: float = 1e6,
) -> dict[str, ct.InputOutputSystem]:
    """The four controllers of the two-link arm study, designed on ``plant``.

    MIMO ZD with every ``lambda_i = lam`` (the computed-torque law with
    ``K_p = lam^2``, ``K_d = 2 lam`` per joint: each joint error obeys
    ``(d/dt + lam)^2 e_i = 0``), MIMO ZGD with gain ``eta``, one PID per
    joint (:func:`~zdcontrol.decentralized_pid`, gains ``pid``) and the
    MIMO LQR tracker (:func:`~zdcontrol.mimo_lqr_tracker`, linearized at the
    origin, ``Q = lqr_q I``, ``R = I``). The LQR weight is chosen for the arm:
    with the tracker's default ``Q = 100 I`` its gains (about 10 N m/rad) are
    weaker than the change of the gravity torque along the paths (up to
    about 20 N m), and joint 1 falls past the vertical (max error 3.5 rad);
    ``Q = 1e6 I`` gives a stiff, still unsaturated baseline.

    Parameters
    ----------
    plant : AffineSystem, optional
        Design model (default: :func:`~zdcontrol.plants.two_link_arm`).
    lam : float, default 5.0
        ZD design parameter.
    eta : float, default 1e3
        ZGD gain.
    pid : tuple of float, default (400, 200, 40)
        ``(kp, ki, kd)`` of every joint's PID.
    lqr_q : float, default 1e6
        The LQR state weight (times the identity).

    Returns
    -------
    dict of str to control.InputOutputSystem
        Keys ``ZD, ZGD, PID, LQR``; outputs ``tau1, tau2``.

    Examples
    --------
    >>> controllers = arm_controllers()
    >>> list(controllers), controllers["PID"].input_labels
    (['ZD', 'ZGD', 'PID', 'LQR'], ['e1', 'e2'])
    """
    plant = two_link_arm() if plant is None else plant
    return {
        "ZD": zd_controller(plant, lam),
        "ZGD": zgd_controller(plant, lam, eta=eta),
        "PID": decentralized_pid(plant, *pid),
        "LQR": mimo_lqr_tracker(plant, Q=lqr_q * np.eye(plant.nstates)),
    }


def arm_scenarios(quick: bool = False) -> list[Scenario]:
    """The scenarios of the two-link arm study (outputs the joint angles).

    ``paths``: ``q1d = 0.5 (1 - cos t)``, ``q2d = 0.3 sin(t)^2`` (both start
    at rest at zero with zero velocity, so a law that tracks exactly has no
    transient from the arm at rest in ``q = 0``); ``slow``: ``q1d = 0.8 sin(t/2)^2``,
    ``q2d = -0.4 (1 - cos(t/2))``; ``payload``: ``paths`` on an arm whose
    second link's mass is 50 % larger (``m2 = 1.5`` kg, a payload the
    controllers do not know); ``torque``: ``paths`` with constant
    disturbance torques of 2 and 1 N m on the joints from a quarter of the
    horizon.

    Parameters
    ----------
    quick : bool, default False
        As :func:`default_scenarios`.

    Returns
    -------
    list of Scenario
        The four arm scenarios, in the order above.

    Examples
    --------
    >>> [sc.name for sc in arm_scenarios()]
    ['paths', 'slow', 'payload', 'torque']
    >>> arm_scenarios()[2].plant_params
    {'m2': 1.5}
    """
    T = 6.0 if quick else 20.0
    paths = ("0.5*(1 - cos(t))", "0.3*sin(t)**2")
    return [
        Scenario(
            "paths", paths, T, description="q1d = 0.5 (1 - cos t), q2d = 0.3 sin(t)^2"
        ),
        Scenario(
            "slow",
            ("0.8*sin(t/2)**2", "-0.4*(1 - cos(t/2))"),
            T,
            description="q1d = 0.8 sin(t/2)^2, q2d = -0.4 (1 - cos(t/2))",
        ),
        Scenario(
            "payload",
            paths,
            T,
            plant_params={"m2": 1.5},
            description="paths, second link's mass +50 % (m2 = 1.5 kg)",
        ),
        Scenario(
            "torque",
            paths,
            T,
            disturbance=(2.0, 1.0),
            disturbance_time=T / 4,
            description="paths, torques of 2 and 1 N m on the joints from T/4",
        ),
    ]


def _plots(scenarios, prefix: str = "") -> list[str]:
    return [f"{prefix}{s.name}.png" for s in scenarios]


def _digital(scenarios) -> list[Scenario]:
    base = next((s for s in scenarios if s.name == "path1"), None)
    return [] if base is None else sampled_scenarios(base)


def comparison_files(quick: bool = False) -> list[str]:
    """The files :func:`run_comparison` writes.

    Parameters
    ----------
    quick : bool, default False
        As for :func:`run_comparison` (the scenarios are the same).

    Returns
    -------
    list of str

    Examples
    --------
    >>> names = comparison_files()
    >>> names[:3], "arm_paths.png" in names
    (['comparison.csv', 'step_info.csv', 'comparison.md'], True)
    """
    scenarios = default_scenarios(quick=quick)
    names = ["comparison.csv", "step_info.csv", "comparison.md"]
    names += _plots([*scenarios, *_digital(scenarios)])
    return [*names, "arm_comparison.csv", *_plots(arm_scenarios(quick), "arm_")]


def run_arm_comparison(
    out: str | os.PathLike | OutputDirectory,
    quick: bool = False,
    backend: Literal["auto", "compiled", "control"] = "auto",
    progress: bool = False,
    *,
    overwrite: bool = False,
):
    """Run the two-link arm study and write ``arm_comparison.csv`` and PNGs.

    Parameters
    ----------
    out, quick, backend, progress, overwrite
        As for :func:`run_comparison`, which calls this function with its own.

    Returns
    -------
    table : pandas.DataFrame
        :func:`~zdcontrol.compare`'s table (with the per-joint columns).
    section : str
        The arm section of ``comparison.md``.

    Raises
    ------
    OutputError, OutputExistsError, UnsafeDirectoryError
        As :func:`run_comparison` (the files are checked before the runs).
    """
    scenarios = arm_scenarios(quick=quick)
    names = ["arm_comparison.csv", *_plots(scenarios, "arm_")]
    directory = prepare_out(out, names, overwrite=overwrite)
    controllers = arm_controllers()
    table = compare(
        controllers,
        scenarios,
        two_link_arm(),
        samples_per_second=50.0 if quick else 100.0,
        backend=backend,
        plot_dir=directory,
        plot_prefix="arm_",
        progress=progress,
    )
    directory.write_text("arm_comparison.csv", table.to_csv(index=False))
    return table, arm_report(controllers, scenarios, table)


def run_comparison(
    out: str | os.PathLike | OutputDirectory,
    quick: bool = False,
    backend: Literal["auto", "compiled", "control"] = "auto",
    progress: bool = False,
    *,
    overwrite: bool = False,
):
    """Run the default study and write its files into ``out``.

    Writes ``comparison.csv`` (:func:`~zdcontrol.compare`'s table, with
    the rows of :func:`sampled_scenarios` of ``path1`` for the
    :data:`SAMPLED_CONTROLLERS` after the continuous ones),
    ``step_info.csv`` (:func:`~zdcontrol.step_table` of the ``step``
    scenario), ``comparison.md`` and one PNG per scenario of the
    flexible-joint study, then the two-link arm study
    (:func:`run_arm_comparison`: ``arm_comparison.csv``, ``arm_<scenario>.png``
    and a last section of ``comparison.md``). Every file is checked
    writable before anything is simulated, and written through
    :class:`~zdcontrol.base.files.OutputDirectory` (never through a link,
    replacing only files zdcontrol wrote).

    Parameters
    ----------
    out : path or OutputDirectory
        Output directory (created if needed; see
        :class:`~zdcontrol.base.files.OutputDirectory`).
    quick : bool, default False
        6 s horizons and 50 samples/s instead of 20 s and 100 samples/s.
    backend : {"auto", "compiled", "control"}, default "auto"
        Simulation backend.
    progress : bool, default False
        Print one line per run to standard error.
    overwrite : bool, default False
        Replace files in ``out`` that zdcontrol did not write (``--force``
        on the command line).

    Returns
    -------
    table, steps : pandas.DataFrame
        The metrics table and the step-response table of the flexible-joint
        study (the arm's table is in ``arm_comparison.csv``).

    Raises
    ------
    OutputError
        If ``out`` cannot be created or written (the message names it).
    OutputExistsError
        If a file zdcontrol did not write is in the way, without
        ``overwrite``.
    UnsafeDirectoryError
        If others can write into ``out``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile() as blocker:
    ...     run_comparison(blocker.name + "/sub")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.OutputError: cannot write into '...sub': ...
    """
    directory = prepare_out(out, comparison_files(quick), overwrite=overwrite)
    scenarios = default_scenarios(quick=quick)
    digital = _digital(scenarios)
    rate = 50.0 if quick else 100.0
    responses: dict = {}
    controllers = default_controllers()
    table = compare(
        controllers,
        scenarios,
        flexible_joint(),
        samples_per_second=rate,
        backend=backend,
        plot_dir=directory,
        responses=responses,
        progress=progress,
    )
    chosen = {k: controllers[k] for k in SAMPLED_CONTROLLERS if k in controllers}
    if digital and chosen:
        extra = compare(
            chosen,
            digital,
            flexible_joint(),
            samples_per_second=rate,
            plot_dir=directory,
            progress=progress,
        )
        import pandas as pd

        table = pd.concat([table, extra], ignore_index=True)
        scenarios = [*scenarios, *digital]
    directory.write_text("comparison.csv", table.to_csv(index=False))
    step = next(s for s in scenarios if s.name == "step")
    steps = step_table(
        {c: r for (c, s), r in responses.items() if s == "step"}, float(step.step or 0)
    )
    directory.write_text("step_info.csv", steps.to_csv(index=False))
    text = comparison_report(controllers, scenarios, table, steps, backend)
    _, arm_text = run_arm_comparison(directory, quick, backend, progress)
    directory.write_text("comparison.md", text + "\n" + arm_text)
    return table, steps
