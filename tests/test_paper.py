"""The paper's application (zdcontrol.paper): its scenarios, the feasibility of
the paths, figure numbers against closed forms, the comparison study, the
command line, and its separation from the toolbox."""

import ast
import importlib
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import zdcontrol as zd
from zdcontrol import Scenario
from zdcontrol.cli import main
from zdcontrol.paper import (
    PATHS,
    SCENARIOS,
    ControllerSpec,
    analysis,
    comparison,
    default_scenarios,
    feasible_variant,
    infeasible_intervals,
    output_lower_bound,
    runner,
)
from zdcontrol.plants import flexible_joint

# The command line imports what a command needs when it runs: patch the
# functions in their modules.
reproduce_module = importlib.import_module("zdcontrol.paper.reproduce")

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


# -- the flexible-joint comparison study ---------------------------------------


def test_default_study_content():
    names = [s.name for s in default_scenarios(quick=True)]
    for needed in ("path1", "path2", "step", "mismatch", "noise", "disturbance"):
        assert needed in names
    sat = next(s for s in default_scenarios() if s.name == "saturation")
    assert sat.saturation is not None
    mis = next(s for s in default_scenarios() if s.name == "mismatch")
    assert mis.plant_params["J_l"] == pytest.approx(1.2 * 0.0059)


# -- the toolbox does not depend on its application (see test_layers.py) ------


PACKAGE = Path(zd.__file__).resolve().parent


def _imports(path):
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level:
            yield node.module
            yield from (f"{node.module}.{alias.name}" for alias in node.names)


def test_the_top_level_namespace_is_the_toolbox():
    for name in ("default_controllers", "default_scenarios", "LAMBDA", "ETA"):
        assert name not in zd.__all__ and not hasattr(zd, name)
    modules = {getattr(getattr(zd, n), "__module__", "") for n in zd.__all__}
    assert not any(m.startswith("zdcontrol.paper") for m in modules)


def test_no_backend_choice_or_pyplot_in_the_package():
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                owner = node.func.value
                assert not (
                    node.func.attr == "use"
                    and isinstance(owner, ast.Name)
                    and owner.id == "matplotlib"
                ), path
        assert "matplotlib.pyplot" not in set(_imports(path)), path


# -- a figure's numbers, without its text ---------------------------------------


def _theorem2_error(t, lam=10.0):
    # y1d,s1 from rest (see test_figure3_loop_follows_theorem2_closed_form)
    d = [-PI / 4, -PI / 4, 0.0, PI / 4]
    p = [
        d[0],
        lam * d[0] + d[1],
        lam**2 * d[0] + 2 * lam * d[1] + d[2],
        lam**3 * d[0] + 3 * lam**2 * d[1] + 3 * lam * d[2] + d[3],
    ]
    return np.exp(-lam * t) * (p[0] + p[1] * t + p[2] * t**2 / 2 + p[3] * t**3 / 6)


def test_figure3_numbers_follow_theorem2():
    sc = SCENARIOS["figure3"].quick()
    an = analysis.analyse_linear(sc, runner.linear_runs(sc, quick=True))
    zd_m, gd_m = an.measured["zd"], an.measured["gd"]
    # settling time: the last time |e| > tol of Theorem 2's exact error, on the
    # same sample grid (the exact error crosses 1e-3 once, near 1.3 s)
    t = sc.timepts()
    exact = _theorem2_error(t)
    expected = t[np.flatnonzero(np.abs(exact) > sc.tol)[-1] + 1]
    assert zd_m["convergence_time"] == pytest.approx(expected, abs=sc.solver.dt)
    # after 5 s the exact error is below 1e-15: the residual is the solver's,
    # of the order of its tolerances, and shrinks with them
    assert np.max(np.abs(_theorem2_error(t[t >= 5.0]))) < 1e-15
    assert 0 < zd_m["max_residual_after_transient"] < 1e-7
    by_rtol = an.measured["zd_residual_by_rtol"]
    assert by_rtol["0.001"] > by_rtol["1e-06"] > by_rtol["1e-09"]
    assert by_rtol["1e-09"] == zd_m["max_residual_after_transient"]
    assert gd_m["max_residual_after_transient"] > 1e-2
    assert an.verdict == "better" and an.measured["gd_slower_than_zd"]


def test_figure6_numbers_zd_fails_on_the_dbz_set_before_the_path_reaches_0():
    sc = SCENARIOS["figure6"].quick()
    spec = sc.controllers[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        run = runner.run_controller(sc, spec, label="ZD")
    runs = {"zd": run, "design_warning": None, "others": []}
    an = analysis.analyse_figure6(sc, runs)
    m = an.measured
    assert m["status"] == "singular" and an.verdict == "reproduced"
    # a(x) = 2 K_m K_g (x1 - x3) / (R_m J_h) (by hand) vanishes on x1 = x3
    assert m["dbz_set"] == ["Eq(x1, x3)"]
    assert abs(m["x1_minus_x3_at_stop"]) < 1e-2
    # sin(0.1 pi t) cos(0.2 pi t) first reaches 0 at t = 2.5 (cos(pi/2) = 0)
    t_s = m["singularity"]["t"]
    assert m["first_infeasible_interval"] == pytest.approx([2.5, sc.horizon])
    assert 0.0 < t_s < 2.5
    yd = math.sin(0.1 * PI * t_s) * math.cos(0.2 * PI * t_s)
    assert m["yd_at_stop"] == pytest.approx(yd, rel=1e-12) and yd > 0
    assert run.time[-1] < t_s


def test_figure7_zgd_diverges_inside_the_first_infeasible_interval():
    sc = SCENARIOS["figure7"].quick()
    run = runner.run_controller(sc, sc.controllers[0])
    feas = analysis.feasibility(sc)
    assert feas["infeasible_intervals"][0] == pytest.approx([2.5, 7.5])
    assert run.outcome.status == "diverged"
    assert 2.5 < run.t_stop < 7.5
    # stopped when a signal left the bound: the samples kept are all within it
    # and end less than a sample step before the stop
    kept = max(np.max(np.abs(v)) for v in run.signals.values())
    assert kept <= sc.divergence_bound
    step = sc.timepts()[1] - sc.timepts()[0]
    assert run.time[-1] <= run.t_stop < run.time[-1] + step + 1e-12


# -- the command line ------------------------------------------------------------


def _fail_if_called(*args, **kwargs):
    raise AssertionError("the command ran although its arguments were bad")


def test_compare_checks_out_before_running(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(comparison, "run_comparison", _fail_if_called)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    status = main(["compare", "--quick", "--out", str(blocker / "sub")])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and err.startswith("zdcontrol compare: error:")
    assert "--out: cannot write into" in err and "cannot be created" in err


def test_compare_without_pandas_says_so_before_running(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(comparison, "run_comparison", _fail_if_called)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now fails
    status = main(["compare", "--quick", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert status == 1
    assert len(err.splitlines()) == 1 and err.startswith("zdcontrol compare:")
    assert "need pandas" in err and "zdcontrol[tables]" in err


@pytest.mark.parametrize("command", ["reproduce", "compare"])
def test_cli_usage_errors_are_one_line_with_status_2(command, tmp_path, capsys):
    status = main([command, "--out", str(tmp_path), "--no-such-option"])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1
    assert "unrecognized arguments: --no-such-option" in err
    assert f"see 'zdcontrol {command} --help'" in err


@pytest.mark.parametrize(
    ("command", "target"),
    [("reproduce", "reproduce"), ("compare", "run_comparison")],
)
def test_cli_failures_while_running_are_one_line_with_status_1(
    command, target, tmp_path, capsys, monkeypatch
):
    def fail(*args, **kwargs):
        raise zd.SimulationError("the solver stopped at t = 1; lower rtol")

    module = reproduce_module if command == "reproduce" else comparison
    monkeypatch.setattr(module, target, fail)
    status = main([command, "--quick", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert status == 1
    assert err == f"zdcontrol {command}: error: the solver stopped at t = 1; lower rtol"


@pytest.mark.parametrize("command", [[], ["reproduce"], ["compare"]])
def test_cli_help_documents_the_exit_status(command, capsys):
    assert main([*command, "--help"]) == 0
    out = capsys.readouterr().out
    assert "exit status" in out
    for code in ("0 ", "1 ", "2 ", "130"):
        assert f"\n  {code}" in out


def test_compare_cli_writes_table_markdown_and_plots(tmp_path, monkeypatch):
    plant = flexible_joint()
    monkeypatch.setattr(
        comparison,
        "default_scenarios",
        lambda quick=False: [
            Scenario("sine", "0.2*sin(t)", 0.5),
            Scenario("step", step=0.5, t_final=0.5),
        ],
    )
    monkeypatch.setattr(
        comparison,
        "default_controllers",
        lambda plant_=None: {"ZD": zd.zd_controller(plant, 10)},
    )
    arm = zd.plants.two_link_arm()
    monkeypatch.setattr(
        comparison,
        "arm_scenarios",
        lambda quick=False: [Scenario("paths", ("0.2*sin(t)**2", "0"), 0.5)],
    )
    monkeypatch.setattr(
        comparison,
        "arm_controllers",
        lambda plant_=None: {"ZD": zd.zd_controller(arm, 5)},
    )
    status = main(
        ["compare", "--out", str(tmp_path), "--quick", "--backend", "control"]
    )
    assert status == 0
    arm_table = pd.read_csv(tmp_path / "arm_comparison.csv")
    assert arm_table.status.tolist() == ["ok"] and "max_error[2]" in arm_table
    assert (tmp_path / "arm_paths.png").exists()
    table = pd.read_csv(tmp_path / "comparison.csv")
    assert list(table.columns[:2]) == ["controller", "scenario"]
    assert "iae" in table.columns and "ise" in table.columns
    assert len(table) == 2 and set(table.status) == {"ok"}
    md = (tmp_path / "comparison.md").read_text()
    assert "| controller | scenario |" in md
    assert "# Two-link arm" in md and "| max_error[1] |" in md
    assert (tmp_path / "sine.png").exists() and (tmp_path / "step.png").exists()
    steps = pd.read_csv(tmp_path / "step_info.csv")
    assert list(steps.controller) == ["reference", "ZD"]


def test_cli_interrupt_is_one_line_with_status_130(tmp_path, capsys, monkeypatch):
    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(reproduce_module, "reproduce", interrupt)
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 130
    assert capsys.readouterr().err.strip() == "zdcontrol reproduce: interrupted"
