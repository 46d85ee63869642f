"""The paper's scenarios (zdcontrol.paper): contents, feasibility analysis."""

import math

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.paper import (
    PATHS,
    SCENARIOS,
    ControllerSpec,
    feasible_variant,
    infeasible_intervals,
    output_lower_bound,
)
from zdcontrol.plants import flexible_joint

PI = math.pi


def test_every_figure_has_a_scenario_with_reasons():
    assert list(SCENARIOS) == [f"figure{n}" for n in range(3, 9)]
    for key, sc in SCENARIOS.items():
        assert sc.key == key and sc.in_paper and sc.claim
        for topic in ("lambdas", "x0", "horizon", "solver"):
            assert sc.reasons.get(topic), (key, topic)
        assert sc.horizon > sc.t_transient
        quick = sc.quick()
        assert quick.horizon > quick.t_transient
        assert quick.horizon <= sc.horizon


def test_paper_paths_and_controllers():
    assert SCENARIOS["figure3"].path == PATHS["y1d,s1"]
    assert SCENARIOS["figure5"].path == PATHS["y1d,s2"]
    assert SCENARIOS["figure6"].path == SCENARIOS["figure7"].path == PATHS["y2d,s1"]
    assert SCENARIOS["figure8"].path == PATHS["y2d,s2"]
    kinds = {k: [c.kind for c in sc.controllers] for k, sc in SCENARIOS.items()}
    assert kinds["figure3"] == kinds["figure5"] == ["zd", "gd"]
    assert kinds["figure6"] == ["zd"]
    assert kinds["figure7"] == kinds["figure8"] == ["zgd"]
    # Figure 4 uses the paper's two values, lambda = 5 and 10.
    assert [c.lambdas for c in SCENARIOS["figure4"].controllers] == [5.0, 10.0]
    assert SCENARIOS["figure4"].n_initial >= 20


def test_controller_spec_errors():
    plant = flexible_joint()
    with pytest.raises(zd.DesignError, match="unknown controller kind"):
        ControllerSpec("pid").build(plant)
    with pytest.raises(zd.DesignError, match="needs eta"):
        ControllerSpec("zgd", 5.0).build(plant)


def test_output_lower_bound():
    assert output_lower_bound(flexible_joint(output="nonlinear")) == 0.0
    assert output_lower_bound(flexible_joint()) is None


def test_infeasible_intervals_of_y2ds1_match_closed_form_zeros():
    # sin(0.1 pi t) = 0 at t = 10k, cos(0.2 pi t) = 0 at t = 2.5 + 5k (all simple
    # zeros, never coincident); by the signs of the factors (sin > 0 on
    # (0, 10), cos < 0 on (2.5, 7.5) ...) the product is negative on:
    expected = [
        (2.5, 7.5),
        (10, 12.5),
        (17.5, 20),
        (22.5, 27.5),
        (30, 32.5),
        (37.5, 39),
    ]
    found = infeasible_intervals(PATHS["y2d,s1"], 39.0)
    assert len(found) == len(expected)
    np.testing.assert_allclose(np.array(found), np.array(expected), atol=1e-9)


def test_infeasible_intervals_of_y2ds2_match_closed_form_zeros():
    # sin(0.5 t) exp(-t/5) = 0 at t = 2 pi k; negative on (2 pi (2m+1), 2 pi (2m+2)).
    expected = [(2 * PI, 4 * PI), (6 * PI, 8 * PI)]
    found = infeasible_intervals(PATHS["y2d,s2"], 30.0)
    assert len(found) == 2
    np.testing.assert_allclose(np.array(found), np.array(expected), atol=1e-9)


def test_infeasible_intervals_edges_and_levels():
    # A zero exactly at the horizon bounds nothing; a path starting below the
    # level starts an interval at 0; a level shifts the crossings.
    found = infeasible_intervals(PATHS["y2d,s1"], 10.0)
    np.testing.assert_allclose(found, [(2.5, 7.5)], atol=1e-9)
    found = infeasible_intervals("cos(t)", 5.0, level=0.5)
    np.testing.assert_allclose(found, [(PI / 3, 5.0)], atol=1e-9)
    np.testing.assert_allclose(infeasible_intervals("t - 1", 3.0), [(0.0, 1.0)])
    with pytest.raises(zd.ReferenceSignalError):
        infeasible_intervals("log(t - 1)", 3.0)


@pytest.mark.parametrize("key", ["figure7", "figure8"])
def test_feasible_variant_is_feasible_and_labelled(key):
    variant = feasible_variant(SCENARIOS[key])
    assert not variant.in_paper and "not in the paper" in variant.title
    assert infeasible_intervals(variant.path, variant.horizon, 0.0) == []
    assert infeasible_intervals(variant.path, variant.horizon, 0.25 - 1e-9) == []


def test_figure3_loop_follows_theorem2_closed_form():
    # From x = 0 all Lie derivatives L_f^k h1 vanish, so e^(k)(0) = -yd^(k)(0)
    # with yd = pi/4 sin t + pi/4: e(0), e'(0), e''(0), e'''(0) =
    # -pi/4, -pi/4, 0, pi/4. With four roots -lambda, p(t) = exp(lambda t) e(t)
    # is a cubic with p^(k)(0) = sum_j C(k, j) lambda^(k-j) e^(j)(0).
    sc = SCENARIOS["figure3"]
    lam = 10.0
    d = [-PI / 4, -PI / 4, 0.0, PI / 4]
    p = [
        d[0],
        lam * d[0] + d[1],
        lam**2 * d[0] + 2 * lam * d[1] + d[2],
        lam**3 * d[0] + 3 * lam**2 * d[1] + 3 * lam * d[2] + d[3],
    ]
    t = np.linspace(0, 3, 301)
    exact = np.exp(-lam * t) * (p[0] + p[1] * t + p[2] * t**2 / 2 + p[3] * t**3 / 6)
    resp = zd.simulate(sc.loop(sc.controllers[0]), t, rtol=1e-10, atol=1e-12)
    e = resp.outputs[list(resp.output_labels).index("e")]
    np.testing.assert_allclose(e, exact, atol=1e-7)
