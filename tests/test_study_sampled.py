"""Sampled-data scenarios of the comparison study (issue 14).

Expected values come from a second path: the same loop run by
:func:`zdcontrol.digital.simulate_sampled` called directly, and the measured
O(T) law of the zero-order hold in docs/digital.md (max |e| = 6.19e-3 at
T = 5e-3 on [5, 11] s for ZD on path1).
"""

import math

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.analysis.study import Scenario, compare
from zdcontrol.digital import extended_observer, simulate_sampled

PATH1 = "pi*sin(t)/4 + pi/4"


@pytest.fixture(scope="module")
def plant():
    return zd.plants.flexible_joint()


def _max_error(resp, t0):
    e = resp.outputs[list(resp.output_labels).index("e")]
    return float(np.max(np.abs(e[resp.time >= t0 - 1e-12])))


def test_zoh_scenario_matches_simulate_sampled_and_the_O_T_law(plant):
    ctrl = zd.zd_controller(plant, 10)
    sc = Scenario("zoh", PATH1, t_final=11.0, t_transient=5.0, sample_time=5e-3)
    table = compare({"ZD": ctrl}, [sc], plant, samples_per_second=100)
    row = table.iloc[0]
    assert row.status == "ok" and row.t_end == 11.0
    direct = simulate_sampled(
        plant, ctrl, zd.reference(PATH1, 4), 5e-3, np.linspace(0, 11, 1101)
    )
    assert row.max_error == pytest.approx(_max_error(direct, 5.0), rel=1e-9)
    # docs/digital.md: 6.19e-3 at T = 5e-3 (O(T), slope 1.00).
    assert 6.19e-3 / 1.2 < row.max_error < 6.19e-3 * 1.2
    # the continuous, full-state loop tracks exactly (error far below O(T)).
    cont = compare(
        {"ZD": ctrl},
        [Scenario("c", PATH1, t_final=11.0, t_transient=5.0)],
        plant,
        backend="control",
    )
    assert cont.max_error.iloc[0] < 1e-6


def test_encoder_scenario_matches_simulate_sampled_and_refusals_are_rows(plant):
    ctrl = zd.zd_controller(plant, 10)
    sc = Scenario(
        "enc",
        PATH1,
        t_final=2.0,
        t_transient=1.0,
        sample_time=1e-3,
        encoder_counts=4096,
        measured=("x1", "x3"),
        observer=True,
        noise_std=1e-4,
        seed=3,
    )
    controllers = {
        "ZD": ctrl,
        "PID": zd.pid_controller(plant),
        "IZD": zd.zd_controller(plant, 10, integral=True, name="izd"),
    }
    table = compare(controllers, [sc], plant, samples_per_second=100)
    direct = simulate_sampled(
        plant,
        ctrl,
        zd.reference(PATH1, 4),
        1e-3,
        np.linspace(0, 2, 201),
        quantization=4096,
        noise=1e-4,
        seed=3,
        observer=extended_observer(plant, ("x1", "x3"), dt=1e-3),
    )
    zd_row, pid_row, izd_row = (table.iloc[k] for k in range(3))
    assert zd_row.status == "ok"
    assert zd_row.max_error == pytest.approx(_max_error(direct, 1.0), rel=1e-9)
    for row in (pid_row, izd_row):
        assert row.status == "refused"
        assert math.isnan(row.t_end) and math.isnan(row.max_error)


def test_sampled_run_beyond_the_divergence_bound_is_a_diverged_row(plant):
    sc = Scenario("zoh", PATH1, t_final=1.0, sample_time=1e-3)
    responses = {}
    table = compare(
        {"ZD": zd.zd_controller(plant, 10)},
        [sc],
        plant,
        divergence_bound=0.9,  # y and yd rise from pi/4 to pi/2 by t = 1
        responses=responses,
    )
    row = table.iloc[0]
    assert row.status == "diverged" and 0.0 < row.t_end < 1.0
    assert math.isnan(row.max_error)
    resp = responses["ZD", "zoh"]
    # the response holds the samples before the stop, every one within the
    # bound; the stop is where a signal first left it
    assert resp.outcome.status == "diverged" and resp.outcome.t_stop == row.t_end
    assert resp.time[-1] < row.t_end
    assert np.max(np.abs(resp.outputs)) <= 0.9
    assert "exceeded the divergence bound 0.9" in resp.outcome.message
