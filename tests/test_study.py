"""Tracking metrics, step figures, run outcomes and the comparative study.

The metric checks use signals whose integrals are known in closed form; the
run-outcome checks use loops whose fate is known by hand (an unstable linear
loop, a law dividing by zero at the initial state); the study checks use
short horizons (about a second of simulated time).
"""

import math
import warnings

import control as ct
import numpy as np
import pandas as pd
import pytest

import zdcontrol as zd
from zdcontrol.analysis.study import (
    DIVERGENCE_BOUND,
    METRICS,
    Scenario,
    compare,
    markdown_table,
    overlay_plot,
    run_loop,
    step_table,
)
from zdcontrol.blocks.baselines import pid_controller
from zdcontrol.blocks.saturation import saturation
from zdcontrol.exceptions import ModelError
from zdcontrol.plants import flexible_joint

T = 6.0


def _response(t, e, u):
    return ct.TimeResponseData(
        t, np.vstack([e, u]), output_labels=["e", "u"], issiso=False
    )


@pytest.fixture(scope="module")
def exp_metrics():
    t = np.linspace(0, T, 60001)
    return zd.tracking_metrics(
        _response(t, -np.exp(-t), np.sin(t)), t_transient=2.0, tol=1e-2, t_final=T
    )


def test_metrics_closed_form_integrals(exp_metrics):
    m = exp_metrics
    assert m.iae == pytest.approx(1 - math.exp(-T), rel=1e-6)
    assert m.ise == pytest.approx((1 - math.exp(-2 * T)) / 2, rel=1e-6)
    assert m.itae == pytest.approx(1 - (T + 1) * math.exp(-T), rel=1e-6)
    # integral of sin^2 over [0, T]
    assert m.energy_u == pytest.approx(T / 2 - math.sin(2 * T) / 4, rel=1e-6)
    assert m.peak_u == pytest.approx(1.0, abs=1e-6)


def test_metrics_steady_state_window(exp_metrics):
    m = exp_metrics
    assert m.max_error == pytest.approx(math.exp(-2.0), rel=1e-6)
    # sqrt of the mean of exp(-2t) over [2, T]
    mean = (math.exp(-4.0) - math.exp(-2 * T)) / 2 / (T - 2.0)
    assert m.rms_residual == pytest.approx(math.sqrt(mean), rel=1e-6)
    # |e| = exp(-t) <= 1e-2 from t = ln 100 on (grid step 1e-4)
    assert m.settling_time == pytest.approx(math.log(100), abs=2e-4)
    assert m.finished


def test_metrics_unfinished_run():
    t = np.linspace(0, 1, 11)
    m = zd.tracking_metrics(_response(t, 0 * t, 0 * t), t_final=2.0)
    assert not m.finished


def test_step_table_first_order_closed_form():
    # y = 1 - exp(-t): rise 10-90 % = ln 9, 2 % settling = ln 50, no overshoot
    t = np.linspace(0, 20, 200001)
    y = 1 - np.exp(-t)
    resp = ct.TimeResponseData(
        t, np.vstack([y, y]), output_labels=["y", "yd"], issiso=False
    )
    row = step_table({"first": resp}, 1.0).set_index("controller").loc["first"]
    assert row.rise_time == pytest.approx(math.log(9), abs=2e-4)
    assert row.settling_time == pytest.approx(math.log(50), abs=2e-4)
    assert row.overshoot == pytest.approx(0.0, abs=1e-9)


def test_step_table_second_order_overshoot():
    zeta, wn = 0.3, 2.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.linspace(0, 30, 300001)
    y = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    resp = ct.TimeResponseData(
        t, np.vstack([y, y]), output_labels=["y", "yd"], issiso=False
    )
    table = step_table({"2nd": resp}, 1.0)
    row = table.set_index("controller").loc["2nd"]
    expected = 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert row.overshoot == pytest.approx(expected, rel=1e-4)
    assert row.peak_time == pytest.approx(math.pi / wd, abs=1e-3)
    assert list(table.controller) == ["reference", "2nd"]


def test_step_table_never_reaching_is_inf_not_nan():
    t = np.linspace(0, 1, 101)
    y = 0.5 * t
    resp = ct.TimeResponseData(
        t, np.vstack([y, y]), output_labels=["y", "yd"], issiso=False
    )
    row = step_table({"slow": resp}, 1.0).iloc[1]
    assert math.isinf(row.rise_time) and math.isinf(row.settling_time)
    assert row.steady_state_error == pytest.approx(0.5)


def test_step_scenario_gives_one_path_to_every_controller():
    sc = Scenario("st", step=0.5, t_final=1.0)
    assert sc.reference(0).path == sc.reference(4).path
    with pytest.raises(zd.ReferenceSignalError, match="step_order"):
        sc.reference(5)


def test_saturation_block():
    sat = saturation(1.5)
    out = [float(sat.output(0, [], [v])[0]) for v in (-4.0, -1.0, 0.2, 9.0)]
    assert out == [-1.5, -1.0, 0.2, 1.5]
    with pytest.raises(ModelError):
        saturation(0.0)


def test_scenario_validation():
    with pytest.raises(ModelError, match="exactly one"):
        Scenario("both", "sin(t)", step=1.0)
    with pytest.raises(ModelError, match="t_final"):
        Scenario("neg", "sin(t)", t_final=-1)
    with pytest.raises(ModelError, match="identifier"):
        Scenario("a b", "sin(t)")


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    plant = flexible_joint()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        # designed on y2 = x1^2 + x3^2, its law divides by x1 - x3, which is
        # zero at the initial state: a run that hits a singularity at t = 0
        singular = zd.zd_controller(flexible_joint(output="nonlinear"), 5, name="zd2")
    controllers = {
        "ZD": zd.zd_controller(plant, 10),
        "PID": pid_controller(plant),
        "singular": singular,
        # linear loop poles at +24 +- 38j: unstable
        "unstable": pid_controller(plant, kp=300, ki=0, kd=0, name="bad"),
    }
    scenarios = [
        Scenario("sine", "0.3*sin(t)", 1.0),
        Scenario(
            "harsh",
            step=0.5,
            t_final=1.0,
            noise_std=1e-4,
            disturbance=0.1,
            disturbance_time=0.5,
            saturation=3.0,
            plant_params={"J_l": 0.0059 * 1.2},
        ),
    ]
    out = tmp_path_factory.mktemp("study")
    responses = {}
    table = compare(
        controllers,
        scenarios,
        plant,
        samples_per_second=50,
        backend="control",
        plot_dir=out,
        responses=responses,
        rtol=1e-6,
        atol=1e-8,
    )
    return table, responses, out, scenarios


def test_compare_one_row_per_pair(small_study):
    table, _, _, scenarios = small_study
    assert len(table) == 4 * len(scenarios)
    pairs = set(zip(table.controller, table.scenario, strict=True))
    assert len(pairs) == len(table)
    assert list(table.columns[:4]) == ["controller", "scenario", "status", "t_end"]
    assert all(m in table.columns for m in METRICS)
    assert all(c == c.lower() for c in table.columns)


def test_compare_marks_failed_runs(small_study):
    table, responses, _, _ = small_study
    rows = table.set_index(["controller", "scenario"])
    assert rows.loc[("singular", "sine"), "status"] == "singular"
    assert rows.loc[("singular", "sine"), "t_end"] == pytest.approx(0.0, abs=1e-9)
    assert rows.loc[("unstable", "sine"), "status"] == "diverged"
    # The unstable loop is stopped when a signal leaves the bound: its
    # response holds the samples before that time, all within the bound.
    t_end = rows.loc[("unstable", "sine"), "t_end"]
    assert 0 < t_end < 1.0
    unstable = responses["unstable", "sine"]
    assert unstable.time[-1] <= t_end < unstable.time[-1] + 0.05
    assert np.max(np.abs(unstable.outputs)) <= DIVERGENCE_BOUND
    assert ("singular", "sine") not in responses
    assert set(table.status) <= {"ok", "diverged", "singular", "solver failure"}
    finished = table[table.status == "ok"]
    assert not finished[list(METRICS)].isna().any().any()
    failed = table[table.status != "ok"]
    assert failed[list(METRICS)].isna().all().all()


def test_compare_good_runs_track(small_study):
    table, _, _, _ = small_study
    rows = table.set_index(["controller", "scenario"])
    assert rows.loc[("ZD", "sine"), "status"] == "ok"
    # the ZD error obeys a 4th-order linear ODE with poles at -10
    assert rows.loc[("ZD", "sine"), "max_error"] < 0.05
    assert rows.loc[("PID", "harsh"), "status"] == "ok"


def test_compare_sees_the_command_before_the_saturation(small_study):
    _, responses, _, _ = small_study
    # the plant input is saturated at 3; the controller's command is not
    resp = responses["unstable", "harsh"]
    u = resp.outputs[list(resp.output_labels).index("u")]
    assert np.max(np.abs(u)) > 3.0


def test_compare_writes_one_png_per_scenario(small_study):
    _, _, out, scenarios = small_study
    assert sorted(p.name for p in out.glob("*.png")) == sorted(
        f"{s.name}.png" for s in scenarios
    )


def test_overlay_plot_axes(small_study):
    _, responses, _, _ = small_study
    fig = overlay_plot(
        {"ZD": responses["ZD", "sine"], "PID": responses["PID", "sine"]},
        "sine",
        {"unstable": "diverged"},
    )
    ax_y, _, ax_u = fig.axes
    assert ax_u.get_xlabel().startswith("time")
    labels = [t.get_text() for t in ax_y.get_legend().get_texts()]
    assert labels == ["desired $y_{d}$", "ZD", "PID"]
    assert "unstable (diverged)" in fig._suptitle.get_text()


def test_compare_reports_progress(capsys):
    plant = flexible_joint()
    compare(
        {"ZD": zd.zd_controller(plant, 10)},
        [Scenario("a", "sin(t)", 0.5), Scenario("b", "cos(t)", 0.5)],
        plant,
        samples_per_second=20,
        progress=True,
    )
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(":")[0] for line in lines] == ["[1/2] a / ZD", "[2/2] b / ZD"]
    assert all(": ok (" in line for line in lines)


def test_markdown_table():
    table = pd.DataFrame({"name": ["a", "b"], "x": [1 / 3, math.nan]})
    assert markdown_table(table, 2).splitlines() == [
        "| name | x |",
        "|---|---|",
        "| a | 0.33 |",
        "| b | nan |",
    ]


# -- run outcomes ---------------------------------------------------------------


@pytest.fixture(scope="module")
def unstable_loop():
    # u = -300 e on the linearized plant: closed-loop poles at +24 +- 38j
    plant = flexible_joint()
    pid = pid_controller(plant, kp=300, ki=0, kd=0, name="bad")
    return zd.closed_loop(plant, pid, zd.reference("0.3*sin(t)", 0))


def test_run_loop_ok_returns_the_whole_response():
    plant = flexible_joint()
    ref = zd.reference("0.1", 4)
    loop = zd.closed_loop(plant, zd.zd_controller(plant, 10), ref)
    t = np.linspace(0, 1, 51)
    resp = run_loop(loop, t, backend="control")
    assert resp.outcome == zd.RunOutcome("ok", 1.0)
    np.testing.assert_array_equal(resp.time, t)
    # yd = 0.1 from rest at x = 0, where f(0) = 0 and so L_f^k h1(0) = 0: four
    # poles at -10 from e(0) = -0.1 and zero derivatives, so
    # e = -0.1 exp(-10 t) (1 + 10 t + 50 t^2 + 500/3 t^3)
    e = resp.outputs[list(resp.output_labels).index("e")]
    exact = -0.1 * np.exp(-10 * t) * (1 + 10 * t + 50 * t**2 + 500 / 3 * t**3)
    np.testing.assert_allclose(e, exact, atol=1e-6)


def test_run_loop_stops_a_diverging_run_at_the_bound(unstable_loop):
    t = np.linspace(0, 2, 201)
    resp = run_loop(unstable_loop, t, divergence_bound=50.0, backend="control")
    assert resp.outcome.status == "diverged" and not resp.outcome.ok
    assert isinstance(resp.outcome.error, zd.DivergenceError)
    # the samples kept are the ones before the stop, all within the bound
    values = np.vstack([resp.outputs, resp.states])
    assert np.max(np.abs(values)) <= 50.0
    assert resp.time[-1] <= resp.outcome.t_stop < 2.0
    assert resp.outcome.t_stop - resp.time[-1] <= t[1] - t[0] + 1e-12


def test_run_loop_records_a_singularity_instead_of_raising():
    # designed on y2 = x1^2 + x3^2, the ZD law divides by a(x) ~ x1 - x3,
    # zero at the initial state x = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        system = flexible_joint(output="nonlinear")
        ctrl = zd.zd_controller(system, 5)
    loop = zd.closed_loop(system, ctrl, zd.reference("0.5", 2))
    resp = run_loop(loop, np.linspace(0, 1, 11), backend="control")
    assert resp.outcome.status == "singular"
    assert resp.outcome.t_stop == pytest.approx(0.0, abs=1e-12)
    assert isinstance(resp.outcome.error, zd.SingularityError)
    assert resp.time.size <= 1
