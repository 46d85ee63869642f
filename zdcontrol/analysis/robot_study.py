"""A comparative study on the Franka Panda: paths, a payload, a torque disturbance.

:func:`panda_study` is :func:`~zdcontrol.compare` on the Panda of
example-robot-data (its seven arm joints, the fingers locked), in joint space
(``y = q``) or task space (``y`` the position of the hand's tool centre
point, frame ``panda_hand_tcp``). The scenarios (:func:`panda_scenarios`) are
:class:`~zdcontrol.Scenario` objects and the runs go through
:func:`~zdcontrol.compare` like any study (one :func:`~zdcontrol.closed_loop`
and one :func:`~zdcontrol.run_loop` per pair), so the table has its columns:

- ``hold``: hold the start pose (the regulation case);
- ``path``: joint sinusoids ``q_j(t) = q0_j + a sin((j + 1) t / 2)`` (rad), or a
  horizontal circle of radius ``a`` (m) at 1 rad/s about the start point;
- ``payload``: the path, the plant carrying a point mass at the flange
  (frame ``panda_link8``; the model's parameter ``payload``, added to the
  inertia of the last link) while every controller keeps the nominal arm;
- ``disturbance``: the path, a torque step on the four large joints (1 to 4)
  from a quarter of the horizon (the wrist's inertia is 20 to 100 times
  smaller: under ``lam = 10`` the same step there would turn it by radians).

Every run starts at rest at the pose :data:`PANDA_HOME` (within the joint
limits, away from the singularities of the hand's position).

What to expect from the ZD law in joint space (computed torque on the
nominal arm, ``lam`` per joint): on the nominal plant each joint error
follows ``e'' + 2 lam e' + lam^2 e = 0``; a payload ``m`` leaves, at a held
pose ``q``, ``e = -M(q)^-1 (g_m(q) - g(q)) / lam^2`` with ``g_m - g = m g0
J_z(q)^T`` (``J_z`` the vertical row of the flange's Jacobian), and a torque
step ``d`` the error ``M(q)^-1 d / lam^2``. ``tests/test_robot_study.py``
checks these.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..base.files import OutputDirectory
from ..base.validation import check_choice, check_real
from ..blocks.baselines import decentralized_pid, lqr_tracker
from ..blocks.controllers import zd_controller, zgd_controller
from ..blocks.robust import regularized_zd_controller
from ..exceptions import ArgumentError, DBZWarning
from ..model.robot import RobotModel
from ..plants.urdf import example_urdf, from_urdf
from .study import Scenario, compare

__all__ = [
    "PANDA_FLANGE",
    "PANDA_HOME",
    "PANDA_JOINTS",
    "PANDA_TOOL",
    "panda_controllers",
    "panda_model",
    "panda_scenarios",
    "panda_study",
]

#: The Panda's arm joints (the fingers are locked).
PANDA_JOINTS = tuple(f"panda_joint{k}" for k in range(1, 8))
#: The frame of the flange, where the payload sits.
PANDA_FLANGE = "panda_link8"
#: The frame of the task-space output: the tool centre point of the hand.
PANDA_TOOL = "panda_hand_tcp"
#: The start pose of every run (rad), within the joint limits.
PANDA_HOME = (0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8)

_SPACES = ("joint", "task")
_LAMBDA = 10.0


def panda_model(space: str = "joint") -> RobotModel:
    """The Panda's arm from example-robot-data, its payload at the flange.

    Parameters
    ----------
    space : {"joint", "task"}, default "joint"
        Joint positions as outputs (7), or the position of
        :data:`PANDA_TOOL` (3).

    Returns
    -------
    RobotModel
        With the parameter ``payload`` (0 kg) at :data:`PANDA_FLANGE`.

    Raises
    ------
    MissingDependencyError
        Without the ``robots`` extra.
    ArgumentError
        For another ``space``.

    Examples
    --------
    >>> arm = panda_model("task")
    >>> arm.noutputs, arm.param_values, arm.payload_frame
    (3, {'payload': 0.0}, 'panda_link8')
    """
    check_choice(space, "space", _SPACES)
    return from_urdf(
        example_urdf("panda"),
        joints=list(PANDA_JOINTS),
        frame=PANDA_TOOL if space == "task" else None,
        payload_frame=PANDA_FLANGE,
    )


def _hold(values: np.ndarray) -> tuple[str, ...]:
    return tuple(f"{v:.17g} + 0*t" for v in values)


def panda_scenarios(
    model: RobotModel,
    *,
    t_final: float = 2.0,
    amplitude: float | None = None,
    payload: float = 1.0,
    disturbance: float = 1.0,
) -> list[Scenario]:
    """The study's scenarios for a Panda model (see the module docstring).

    Parameters
    ----------
    model : RobotModel
        From :func:`panda_model` (joint or task space).
    t_final : float, default 2.0
        Horizon (s).
    amplitude : float, optional
        Size of the path's motion: rad per joint (default 0.2) or the
        circle's radius in m (default 0.05). 0 holds the start pose in
        every scenario.
    payload : float, default 1.0
        Mass (kg) at the flange in the ``payload`` scenario.
    disturbance : float, default 1.0
        Torque step (N m) on joints 1 to 4 in the ``disturbance`` scenario.

    Returns
    -------
    list of Scenario
        ``hold``, ``path``, ``payload``, ``disturbance``, each starting at
        rest at :data:`PANDA_HOME`.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        For a non-finite or negative ``t_final``, ``amplitude`` or
        ``payload``, a non-finite ``disturbance``, or a model that is not
        the Panda's arm.

    Examples
    --------
    >>> names = [s.name for s in panda_scenarios(panda_model())]
    >>> names
    ['hold', 'path', 'payload', 'disturbance']
    """
    if not isinstance(model, RobotModel) or tuple(model.joints) != PANDA_JOINTS:
        raise ArgumentError(
            f"panda_scenarios needs the Panda's arm from panda_model(), got {model!r}"
        )
    t_final = check_real(t_final, "t_final", low=0.0, low_open=True)
    task = model.frame is not None
    size = 0.05 if task else 0.2
    a = size if amplitude is None else check_real(amplitude, "amplitude", low=0.0)
    mass = check_real(payload, "payload", low=0.0)
    torque = check_real(disturbance, "disturbance")
    x0 = model.state(PANDA_HOME)
    start = dict(zip(model.state_names, x0.tolist(), strict=True))
    path: tuple[str, ...]
    if task:
        p0 = model.output(x0)
        path = (
            f"{p0[0] - a:.17g} + {a:.17g}*cos(t)",
            f"{p0[1]:.17g} + {a:.17g}*sin(t)",
            f"{p0[2]:.17g} + 0*t",
        )
        moving = "a horizontal circle of radius {a} m at 1 rad/s"
    else:
        path = tuple(
            f"{q:.17g} + {a:.17g}*sin({j + 1}*t/2)" for j, q in enumerate(PANDA_HOME)
        )
        moving = "joint sinusoids of {a} rad"
    hold = _hold(model.output(x0))
    return [
        Scenario(
            "hold",
            hold,
            t_final=t_final,
            initial_state=start,
            description="hold the start pose",
        ),
        Scenario(
            "path",
            path,
            t_final=t_final,
            initial_state=start,
            description=moving.format(a=a),
        ),
        Scenario(
            "payload",
            path,
            t_final=t_final,
            initial_state=start,
            plant_params={"payload": mass},
            description=f"the path, {mass} kg at the flange (controllers nominal)",
        ),
        Scenario(
            "disturbance",
            path,
            t_final=t_final,
            initial_state=start,
            disturbance=(torque,) * 4 + (0.0,) * 3,
            disturbance_time=t_final / 4,
            description=f"the path, a {torque} N m torque step on joints 1-4",
        ),
    ]


def panda_controllers(model: RobotModel, *, lam: float = _LAMBDA) -> dict:
    """The study's controllers for a Panda model, designed on the nominal arm.

    Joint space: ZD (computed torque), ZGD, one PID per joint and an LQR at
    :data:`PANDA_HOME`. Task space: ZD (minimum-norm joint acceleration,
    the self-motion damped), ZGD, the regularized ZD and the LQR.

    Parameters
    ----------
    model : RobotModel
        From :func:`panda_model`.
    lam : float, default 10.0
        The ZD laws' decay rate (1/s), per output.

    Returns
    -------
    dict of str to control.InputOutputSystem

    Examples
    --------
    >>> list(panda_controllers(panda_model()))
    ['ZD', 'ZGD', 'PID', 'LQR']
    """
    x0 = model.state(PANDA_HOME)
    with warnings.catch_warnings():  # a frame's A is singular somewhere: Case II
        warnings.simplefilter("ignore", DBZWarning)
        laws = {
            "ZD": zd_controller(model, lam),
            "ZGD": zgd_controller(model, lam, eta=2e3),
        }
        if model.frame is None:
            laws["PID"] = decentralized_pid(model, 400.0, 400.0, 40.0)
        else:
            laws["RZD"] = regularized_zd_controller(model, lam, epsilon=1e-3)
    laws["LQR"] = lqr_tracker(model, xeq=x0)
    return laws


def panda_study(
    space: str = "joint",
    *,
    t_final: float = 2.0,
    amplitude: float | None = None,
    payload: float = 1.0,
    disturbance: float = 1.0,
    controllers: Sequence[str] | None = None,
    samples_per_second: float = 50.0,
    responses: dict | None = None,
    progress: bool = False,
    plot_dir: str | Path | OutputDirectory | None = None,
    plot_prefix: str = "",
):
    """Compare ZD, ZGD and the linear baselines on the Panda.

    :func:`~zdcontrol.compare` of :func:`panda_controllers` over
    :func:`panda_scenarios` on :func:`panda_model` (python-control's
    integrator, LSODA at ``rtol = 1e-8``: the robot's blocks are numeric).

    Parameters
    ----------
    space : {"joint", "task"}, default "joint"
        The outputs: joint positions or the hand's position.
    t_final, amplitude, payload, disturbance
        As :func:`panda_scenarios`.
    controllers : sequence of str, optional
        A subset of :func:`panda_controllers`' names (default all).
    samples_per_second : float, default 50.0
        Output sampling rate.
    responses : dict, optional
        Filled as :func:`~zdcontrol.compare` fills it.
    progress : bool, default False
        One line per run on standard error.
    plot_dir, plot_prefix
        As :func:`~zdcontrol.compare`: one overlay plot per scenario,
        ``<plot_prefix><scenario>.png``.

    Returns
    -------
    pandas.DataFrame
        :func:`~zdcontrol.compare`'s table.

    Raises
    ------
    ArgumentError
        For an unknown ``space`` or controller name, or the errors of
        :func:`panda_scenarios`.

    Examples
    --------
    >>> import warnings, zdcontrol as zd
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", zd.FallbackWarning)
    ...     table = zd.panda_study(t_final=0.2, controllers=["ZD"])
    >>> table.scenario.tolist(), table.status.tolist()
    (['hold', 'path', 'payload', 'disturbance'], ['ok', 'ok', 'ok', 'ok'])
    """
    model = panda_model(space)
    scenarios = panda_scenarios(
        model,
        t_final=t_final,
        amplitude=amplitude,
        payload=payload,
        disturbance=disturbance,
    )
    laws = panda_controllers(model)
    if controllers is not None:
        unknown = [c for c in controllers if c not in laws]
        if unknown or isinstance(controllers, str):
            raise ArgumentError(
                f"unknown controller(s) {unknown or controllers!r} for the {space}-"
                f"space study; choose among {list(laws)}"
            )
        laws = {c: laws[c] for c in controllers}
    return compare(
        laws,
        scenarios,
        model,
        samples_per_second=samples_per_second,
        backend="control",
        responses=responses,
        progress=progress,
        plot_dir=plot_dir,
        plot_prefix=plot_prefix,
    )
