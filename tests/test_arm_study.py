"""The comparative study on a plant with two outputs: the two-link arm.

The expected values are derived by hand: with the arm at rest on its path's
initial point (zero angle, zero velocity), the ZD law (the computed-torque law)
leaves no error at all; under a constant torque ``d`` on the joints the ZD
error obeys ``e'' + 2 lam e' + lam^2 e = M(q)^{-1} d`` (the law cancels the
model exactly, the disturbance enters through ``M^{-1}``), so at a set point
``q*`` (reached smoothly, constant at the end) the offset is
``e_ss = M(q*_2)^{-1} d / lam^2``. With ``d = M(q*_2) (a, 0)`` the offset is
``(a / lam^2, 0)`` exactly (``e2 = 0`` keeps ``q2 = q*_2``, so ``M`` is the
one typed below).
"""

import math

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.analysis.study import METRICS, Scenario, compare, overlay_plot
from zdcontrol.exceptions import ArgumentError, ModelError
from zdcontrol.paper.comparison import arm_controllers, arm_scenarios

LAM = 5.0
Q1, Q2 = 0.4, 0.7  # the set point
A = 1.0  # the offset of joint 1 is A / LAM^2


def mass_matrix(q2, m1=1.0, m2=1.0, l1=1.0, lc1=0.5, lc2=0.5, i1=1 / 12, i2=1 / 12):
    """M(q) of the planar two-link arm (Spong-Hutchinson-Vidyasagar 7.4)."""
    a = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * math.cos(q2)) + i1 + i2
    b = m2 * (lc2**2 + l1 * lc2 * math.cos(q2)) + i2
    return np.array([[a, b], [b, m2 * lc2**2 + i2]])


@pytest.fixture(scope="module")
def arm_study():
    arm = zd.plants.two_link_arm()
    controllers = {
        "ZD": zd.zd_controller(arm, LAM),
        "PID": zd.decentralized_pid(arm, 400, 200, 40),
        "LQR": zd.mimo_lqr_tracker(arm),
    }
    torque = tuple(float(v) for v in mass_matrix(Q2) @ np.array([A, 0.0]))
    scenarios = [
        Scenario("paths", ("0.5*(1 - cos(t))", "0.3*sin(t)**2"), 4.0),
        # a set point reached smoothly (a jump would kick the PID's derivative
        # beyond the divergence bound); exp(-24) ~ 4e-11 at the end
        Scenario(
            "setpoint",
            (f"{Q1}*(1 - exp(-3*t))", f"{Q2}*(1 - exp(-3*t))"),
            8.0,
            disturbance=torque,
        ),
    ]
    responses = {}
    table = compare(
        controllers,
        scenarios,
        arm,
        samples_per_second=50,
        responses=responses,
        rtol=1e-10,
        atol=1e-12,
    )
    return table.set_index(["controller", "scenario"]), responses


def test_arm_study_runs_every_pair(arm_study):
    rows, _ = arm_study
    assert len(rows) == 6 and set(rows.status) == {"ok"}
    for column in (*METRICS, "max_error[1]", "max_error[2]", "peak_u[2]"):
        assert column in rows.columns
    assert not rows.isna().any().any()


def test_arm_study_summary_columns(arm_study):
    rows, _ = arm_study
    for _, row in rows.iterrows():
        assert row.max_error == max(row["max_error[1]"], row["max_error[2]"])
        assert row.iae == pytest.approx(row["iae[1]"] + row["iae[2]"], rel=1e-12)
        assert row.peak_u == max(row["peak_u[1]"], row["peak_u[2]"])


def test_arm_zd_tracks_at_solver_level(arm_study):
    rows, responses = arm_study
    # the arm starts on the path (q = 0, dq = 0): the ZD error stays zero
    assert rows.loc[("ZD", "paths"), "max_error"] < 1e-7
    resp = responses["ZD", "paths"]
    out = dict(zip(resp.output_labels, resp.outputs, strict=True))
    assert np.max(np.abs(out["e1"])) < 1e-7 and np.max(np.abs(out["e2"])) < 1e-7
    # the linear baselines track, less well
    assert 1e-7 < rows.loc[("PID", "paths"), "max_error"] < 0.1


def test_arm_zd_offset_under_a_constant_torque(arm_study):
    rows, responses = arm_study
    resp = responses["ZD", "setpoint"]
    out = dict(zip(resp.output_labels, resp.outputs, strict=True))
    # the transient decays as (1 + 5 t) exp(-5 t), 1e-15 at t = 8
    assert out["e1"][-1] == pytest.approx(A / LAM**2, abs=1e-8)
    assert out["e2"][-1] == pytest.approx(0.0, abs=1e-8)
    assert rows.loc[("ZD", "setpoint"), "max_error[1]"] == pytest.approx(
        A / LAM**2, rel=1e-5
    )
    # the PID's integral action removes a constant offset
    assert rows.loc[("PID", "setpoint"), "status"] == "ok"
    pid = responses["PID", "setpoint"]
    pid_out = dict(zip(pid.output_labels, pid.outputs, strict=True))
    assert abs(pid_out["e1"][-1]) < 1e-3 and abs(pid_out["e2"][-1]) < 1e-3
    assert rows.loc[("LQR", "setpoint"), "status"] == "ok"


def test_arm_study_of_zdcontrol_compare():
    scenarios = arm_scenarios(quick=True)
    assert [s.name for s in scenarios] == ["paths", "slow", "payload", "torque"]
    assert scenarios[2].plant_params == {"m2": 1.5}
    assert scenarios[3].disturbances == (2.0, 1.0)
    assert {s.t_final for s in scenarios} == {6.0}
    assert list(arm_controllers()) == ["ZD", "ZGD", "PID", "LQR"]


ARM = zd.plants.two_link_arm()
ZD = {"ZD": zd.zd_controller(ARM, LAM)}
PATHS = ("sin(t)", "cos(t)")

BAD = [
    (Scenario("one", "sin(t)", 1.0), ModelError, "give one path per output"),
    (
        Scenario("three", ("sin(t)", "0", "0"), 1.0),
        ModelError,
        "3 path(s) for a plant with 2 output(s)",
    ),
    (
        Scenario("mass", PATHS, 1.0, plant_params={"mass2": 1.5}),
        ArgumentError,
        "unknown name 'mass2'",
    ),
    (
        Scenario("dist", PATHS, 1.0, disturbance=(1.0, 2.0, 3.0)),
        ModelError,
        "give one per input",
    ),
    (Scenario("scalar", PATHS, 1.0, disturbance=1.0), ModelError, "give one per input"),
    (Scenario("step", step=0.5, t_final=1.0), ModelError, "single-output reference"),
    (
        Scenario("noisy", PATHS, 1.0, noise_std=1e-3),
        ModelError,
        "single-signal options",
    ),
]


@pytest.mark.parametrize(
    ("scenario", "cls", "fragment"), BAD, ids=[case[0].name for case in BAD]
)
def test_bad_arm_scenarios_are_refused_before_running(scenario, cls, fragment):
    with pytest.raises(cls) as info:
        compare(ZD, [scenario], ARM, samples_per_second=10)
    assert fragment in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"path": ()}, "empty sequence"),
        ({"path": PATHS, "disturbance": (1.0, math.nan)}, "finite"),
        ({"path": PATHS, "disturbance": ("a", 1.0)}, "finite"),
    ],
)
def test_bad_scenario_definitions(kwargs, fragment):
    with pytest.raises(ModelError) as info:
        Scenario("bad", t_final=1.0, **kwargs)
    assert fragment in str(info.value)


def test_arm_overlay_plot_has_one_column_per_joint(arm_study):
    _, responses = arm_study
    fig = overlay_plot(
        {c: responses[c, "paths"] for c in ("ZD", "PID")},
        "paths",
        controls=["tau1", "tau2"],
    )
    assert len(fig.axes) == 6
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[:2] == ["output $y_{1}$", "output $y_{2}$"]
    assert labels[2:4] == [
        "tracking error $|e_{1}| = |y_{1} - y_{1d}|$",
        "tracking error $|e_{2}| = |y_{2} - y_{2d}|$",
    ]
    assert labels[4:] == [r"command $\tau_{1}$", r"command $\tau_{2}$"]
