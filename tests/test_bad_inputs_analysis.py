"""Nonsense arguments to the analysis tools, observers and parser are refused.

Each is refused with a ZDControlError subclass that names the problem and
the fix, instead of returning numbers or raising a raw error (issue 22).
"""

import math

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.digital import extended_observer

T = np.linspace(0, 10, 1001)
Y = 1 - np.exp(-T)


@pytest.fixture(scope="module")
def step():
    return ct.TimeResponseData(
        T, np.vstack([Y, Y]), output_labels=["y", "yd"], issiso=False
    )


@pytest.fixture(scope="module")
def decay():
    return ct.TimeResponseData(
        T, np.vstack([np.exp(-T), 0 * T]), output_labels=["e", "u"], issiso=False
    )


@pytest.fixture(scope="module")
def study():
    plant = zd.plants.pendulum()
    return plant, zd.zd_controller(plant, [2, 3]), zd.Scenario("s", "sin(t)", 1.0)


@pytest.mark.parametrize("base", ["0", "1", "-2", "0.0", "t", "t + 1"])
def test_a_log_base_that_is_not_a_positive_number_other_than_1(base):
    with pytest.raises(zd.ExpressionError, match="base of log must be a positive"):
        zd.reference(f"log(t + 2, {base})", 1)
    with pytest.raises(zd.ExpressionError, match="base of log"):
        zd.AffineSystem(["x"], [f"log(x + 2, {base})"], [1], "x")


def test_a_log_base_of_2_is_the_binary_log():
    ref = zd.reference("log(t + 2, 2)", 1)
    out = np.asarray(ref.output(2.0, [], []), dtype=float)
    np.testing.assert_allclose(out, [2.0, 1 / (4 * math.log(2))])


def test_a_metrics_window_that_ends_before_it_starts(decay):
    with pytest.raises(zd.ArgumentError, match="ends before it starts"):
        zd.tracking_metrics(decay, t_transient=5, t_final=2)
    with pytest.raises(zd.ArgumentError, match="ends before it starts"):
        zd.tracking_metrics(decay, t_final=-1)
    with pytest.raises(zd.ModelError, match=r"0 <= t_transient <= t_final"):
        zd.Scenario("s", "sin(t)", t_final=1.0, t_transient=5.0)
    for bad in (-1.0, math.nan, "1"):
        with pytest.raises(zd.ModelError, match="t_transient"):
            zd.Scenario("s", "sin(t)", t_final=1.0, t_transient=bad)


def test_a_response_without_samples():
    empty = ct.TimeResponseData(
        np.array([]), np.zeros((2, 0)), output_labels=["e", "u"], issiso=False
    )
    with pytest.raises(zd.ArgumentError, match="has no samples"):
        zd.tracking_metrics(empty)
    with pytest.raises(zd.ArgumentError, match=r"responses\['a'\] has no samples"):
        zd.step_table({"a": empty}, 1.0)


@pytest.mark.parametrize(
    "limits, error, fragment",
    [
        ((0.9, 0.1), zd.ArgumentError, r"must increase .* give them as \(0.1, 0.9\)"),
        ((0.5, 0.5), zd.ArgumentError, "are equal"),
        ((0.1, 1.5), zd.ArgumentError, "must be <= 1"),
        ((-0.1, 0.9), zd.ArgumentError, "must be >= 0"),
        ((0.1, 0.5, 0.9), zd.ArgumentError, "pair"),
        ((0.1, math.nan), zd.ArgumentError, "finite"),
        ("ab", zd.ArgumentTypeError, "pair"),
        (0.5, zd.ArgumentTypeError, "pair"),
        ((0.1, "0.9"), zd.ArgumentTypeError, "real number"),
    ],
)
def test_rise_limits_that_are_not_increasing_fractions(step, limits, error, fragment):
    with pytest.raises(error, match=fragment):
        zd.step_table({"a": step}, 1.0, rise_limits=limits)


@pytest.mark.parametrize("threshold", [0, -1, math.nan, 1.5])
def test_a_settling_band_outside_0_1(step, threshold):
    with pytest.raises(zd.ArgumentError, match="settling_threshold"):
        zd.step_table({"a": step}, 1.0, settling_threshold=threshold)


@pytest.mark.parametrize(
    "value, error", [(0, zd.ArgumentError), (math.inf, zd.ArgumentError),
                     ("1", zd.ArgumentTypeError), (True, zd.ArgumentTypeError)],
)  # fmt: skip
def test_a_final_value_that_is_not_a_non_zero_number(step, value, error):
    with pytest.raises(error, match="final_value"):
        zd.step_table({"a": step}, value)


@pytest.mark.parametrize(
    "responses, error, fragment",
    [
        ("x", zd.ArgumentTypeError, "dict of name to response"),
        ([1], zd.ArgumentTypeError, "dict of name to response"),
        ({}, zd.ArgumentError, "is empty"),
        ({"a": None}, zd.ArgumentTypeError, r"responses\['a'\] must be"),
        ({1: "step"}, zd.ArgumentTypeError, "must be strings"),
    ],
)
def test_step_table_of_something_else(responses, error, fragment):
    with pytest.raises(error, match=fragment):
        zd.step_table(responses, 1.0)


def test_step_table_still_gives_the_first_order_figures(step):
    # y = 1 - exp(-t): rise time ln 9, 2 % settling time ln 50 (by hand)
    row = zd.step_table({"a": step}, 1.0).iloc[1]
    assert row.rise_time == pytest.approx(math.log(9), abs=0.01)
    assert row.settling_time == pytest.approx(math.log(50), abs=0.01)


@pytest.mark.parametrize(
    "change, error, fragment",
    [
        ({"controllers": []}, zd.ArgumentTypeError, "controllers must be a dict"),
        ({"controllers": "zd"}, zd.ArgumentTypeError, "controllers must be a dict"),
        ({"controllers": {}}, zd.ArgumentError, "controllers is empty"),
        ({"controllers": {"zd": 3}}, zd.ArgumentTypeError, "python-control block"),
        ({"scenarios": "s"}, zd.ArgumentTypeError, "list of Scenario"),
        ({"scenarios": ["s"]}, zd.ArgumentTypeError, r"scenarios\[0\] must be"),
        ({"scenarios": []}, zd.ArgumentError, "scenarios is empty"),
        ({"scenarios": "one"}, zd.ArgumentTypeError, "wrap one in a list"),
        ({"plant": "p"}, zd.ArgumentTypeError, "plant must be a zdcontrol model"),
        ({"samples_per_second": 0}, zd.ArgumentError, "samples_per_second"),
        ({"samples_per_second": -5.0}, zd.ArgumentError, "samples_per_second"),
        ({"samples_per_second": "50"}, zd.ArgumentTypeError, "samples_per_second"),
        ({"responses": []}, zd.ArgumentTypeError, "responses must be None or a dict"),
    ],
)
def test_compare_with_bad_arguments(study, change, error, fragment):
    plant, ctrl, scenario = study
    kw = {"controllers": {"zd": ctrl}, "scenarios": [scenario], "plant": plant}
    kw.update(change)
    if kw["scenarios"] == "one":
        kw["scenarios"] = scenario
    with pytest.raises(error, match=fragment):
        zd.compare(**kw)


@pytest.mark.parametrize(
    "system",
    [ct.tf([1], [1, 1]), ct.frd([1, 2], [1, 2]), ct.ss(-1, 1, 1, 0, dt=0.1)],
    ids=["tf", "frd", "discrete"],
)
def test_simulate_refuses_what_it_cannot_integrate(system):
    with pytest.raises(zd.ArgumentTypeError, match=r"ct\.ss|discrete-time"):
        zd.simulate(system, T[:5])


def test_simulate_of_a_state_space_system_is_its_solution():
    resp = zd.simulate(ct.ss(-1, 1, 1, 0), T[:101], initial_state=[1.0])
    np.testing.assert_allclose(resp.outputs, np.exp(-T[:101]), rtol=1e-6)


@pytest.mark.parametrize(
    "kw, error, fragment",
    [
        ({"operating_point": [np.nan, 0, 0, 0]}, zd.ArgumentError, "operating_point"),
        ({"operating_point": ["a", 0, 0, 0]}, zd.ArgumentTypeError, "operating_point"),
        ({"operating_point": [0, 0]}, zd.ArgumentError, "4 entries"),
        ({"measurement_noise": 1e-300}, zd.ArgumentError, "is below 1e-150"),
        ({"process_noise": 1e300}, zd.ArgumentError, "must be <= 1e"),
        ({"measurement_noise": 0.0, "dt": 1e-3}, zd.ArgumentError, "noise"),
        ({"measurement_noise": 1e-150}, zd.DesignError, "closer magnitudes"),
        ({"dt": 0.0}, zd.ArgumentError, "dt must be > 0"),
        ({"substeps": 0}, zd.ArgumentError, "substeps"),
    ],
)
def test_observer_arguments(kw, error, fragment):
    with pytest.raises(error, match=fragment):
        extended_observer(zd.plants.flexible_joint(), **kw)


def test_sympy_log_base_is_left_to_sympy():
    # a sympy expression is the user's own: log(x, 2) stays the binary log
    t = sp.Symbol("t", real=True)
    ref = zd.reference(sp.log(t + 2, 2), 0)
    assert float(ref.output(2.0, [], [])[0]) == pytest.approx(2.0)


@pytest.fixture(scope="module")
def arm_run():
    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(plant, zd.zd_controller(plant, 10), zd.reference("sin(t)", 4))
    return plant, zd.simulate(loop, T[:21], backend="control")


@pytest.mark.parametrize(
    "kw, error, fragment",
    [
        ({"figsize": (0, 1)}, zd.ArgumentError, r"figsize\[0\] must be > 0"),
        ({"figsize": (-1, 2)}, zd.ArgumentError, r"figsize\[0\] must be > 0"),
        ({"figsize": (8, math.inf)}, zd.ArgumentError, r"figsize\[1\]"),
        ({"figsize": "ab"}, zd.ArgumentTypeError, "pair"),
        ({"figsize": (1, 2, 3)}, zd.ArgumentError, "got 3 values"),
        ({"traces": ["zz"]}, zd.ArgumentError, r"unknown traces \['zz'\]"),
    ],
)
def test_animation_options(arm_run, kw, error, fragment):
    plant, resp = arm_run
    with pytest.raises(error, match=fragment):
        zd.animate(resp, plant, **kw)


def test_explore_panel_size():
    with pytest.raises(zd.ArgumentError, match=r"panel_size\[0\] must be > 0"):
        zd.explore(lambda ax, lam=1.0: None, {"lam": [1, 2]}, panel_size=(-1, 2),
                   interactive=False)  # fmt: skip


@pytest.mark.parametrize(
    "table, digits, error",
    [
        ([1, 2], 4, zd.ArgumentTypeError),
        (None, 4, zd.ArgumentTypeError),
        ("frame", -1, zd.ArgumentError),
        ("frame", 0, zd.ArgumentError),
        ("frame", 1.5, zd.ArgumentTypeError),
        ("frame", True, zd.ArgumentTypeError),
    ],
)
def test_markdown_table_arguments(table, digits, error):
    import pandas as pd

    from zdcontrol.analysis.study import markdown_table

    if table == "frame":
        table = pd.DataFrame({"a": [1.23456]})
    with pytest.raises(error):
        markdown_table(table, digits)


@pytest.mark.parametrize(
    "responses, error",
    [([1], zd.ArgumentTypeError), ({}, zd.ArgumentError),
     ({"a": "x"}, zd.ArgumentTypeError)],
)  # fmt: skip
def test_overlay_plot_of_something_else(responses, error):
    with pytest.raises(error, match="responses"):
        zd.overlay_plot(responses, "s")


def test_convergence_time_needs_increasing_times():
    with pytest.raises(zd.ArgumentError, match="increase strictly"):
        zd.convergence_time([1.0, 0.0], [1.0, 1.0], 1e-3)
    with pytest.raises(zd.ArgumentError, match="increase strictly"):
        zd.convergence_time([0.0, 0.0, 1.0], [1.0, 1.0, 0.0], 1e-3)
    # |e| = exp(-t) falls below 0.1 at ln 10, first sample after: t = 3 (by hand)
    times = np.arange(6.0)
    assert zd.convergence_time(times, np.exp(-times), 0.1) == 3.0
