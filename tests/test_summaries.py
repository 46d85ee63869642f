"""What print(), repr() and Jupyter show of structures, designs and blocks.

Expected numbers are hand expansions of the ZD polynomials: (s + 10)^4 =
s^4 + 40 s^3 + 600 s^2 + 4000 s + 10000, (s + 3)(s + 4) = s^2 + 7 s + 12,
(s + 5)(s + 6) = s^2 + 11 s + 30; the degrees and Cases are the paper's
(eq. (17) with y1 = x1 + x3: degree 4, Case I; y2 = x1^2 + x3^2: degree 2,
Case II on x1 = x3).
"""

from __future__ import annotations

import warnings

import pytest

import zdcontrol as zd
from zdcontrol.model.numeric import LambdifiedModel


@pytest.fixture(scope="module")
def nonlinear():
    return zd.plants.flexible_joint(output="nonlinear")


def _rows(text: str) -> dict:
    lines = text.splitlines()[1:]
    return dict(line.strip().split(": ", 1) for line in lines)


def test_print_of_a_zd_block_shows_the_law_not_bound_methods():
    ctrl = zd.zd_controller(zd.plants.flexible_joint(), [10] * 4)
    text = str(ctrl)
    assert "bound method" not in text
    assert text.splitlines()[0] == "<ControllerBlock>: zd (zd law for plant)"
    rows = _rows(text)
    assert rows["inputs (9)"] == "x1, x2, x3, x4, yd[0], yd[1], yd[2], yd[3], yd[4]"
    assert rows["outputs (1)"] == "u" and rows["states (0)"] == "none"
    assert rows["lambdas"] == "10, 10, 10, 10"
    assert rows["coefficients"] == "40, 600, 4000, 10000"
    assert rows["relative degree"] == "4"
    assert rows["Case"].startswith("I ")
    assert rows["decoupling"] == "K_g*K_m*K_s/(J_h*J_l*R_m)"
    assert rows["u"].startswith("J_h*J_l*R_m*(") and "characters)" in rows["u"]
    assert rows["guard"].startswith("|L_G L_f^3 h| >= ")


def test_zgd_block_shows_its_own_state_and_eta(nonlinear):
    ctrl = zd.zgd_controller(nonlinear, [5, 5], eta=1e3)
    rows = _rows(str(ctrl))
    assert rows["states (1)"] == "u" and rows["settings"] == "eta = 1000"
    assert rows["coefficients"] == "10, 25"
    assert rows["Case"].startswith("II ")
    assert rows["singular set"] == "[Eq(x1, x3)]"
    assert rows["d(u)/dt"].startswith("-2000.0*K_g*K_m*(x1 - x3)*")


def test_two_outputs_show_one_group_per_output():
    ctrl = zd.zd_controller(zd.plants.two_link_arm(), [[3, 4], [5, 6]])
    text = str(ctrl)
    rows = _rows(text)
    assert rows["degrees"] == "2, 2"
    assert rows["coefficients"] == "(7, 12), (11, 30)"
    assert rows["outputs (2)"] == "tau1, tau2"
    assert "tau1" in rows and "tau2" in rows
    assert text.count("guard: ") == 1  # one row per distinct guard


def test_design_repr_is_one_line_and_str_is_the_summary(nonlinear):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        design = zd.zd_controller(nonlinear, [5, 5]).design
    assert repr(design) == (
        "ControllerDesign(kind='zd', system='plant', degrees=(2,), orders=(2,), case=2)"
    )
    assert repr(design.zd) == (
        "ZDDesign(system='plant', degrees=(2,), orders=(2,), case=2)"
    )
    assert str(design).splitlines()[0] == repr(design)
    html = design._repr_html_()
    assert html.startswith("<table><caption>ControllerDesign(kind=&#x27;zd&#x27;")
    row = '<th style="text-align:left">singular set</th><td>[Eq(x1, x3)]</td>'
    assert row in html


def test_relative_degree_prints_its_structure(nonlinear):
    rd = nonlinear.relative_degree()
    text = str(rd)
    assert text.splitlines()[0] == "RelativeDegree (2; Case II)"
    assert _rows(text)["decoupling"] == "2*K_g*K_m*(x1 - x3)/(J_h*R_m)"
    assert "Case II" in rd._repr_html_() and "&lt;" not in rd._repr_html_()[:30]
    vrd = zd.plants.two_link_arm().vector_relative_degree()
    assert str(vrd).splitlines()[0] == "VectorRelativeDegree (2, 2; Case I)"
    # the dataclass repr keeps every field (a debugging view)
    assert repr(rd).startswith("RelativeDegree(degrees=(2,), decoupling=")


def test_numeric_model_block_says_it_evaluates_numerically():
    arm = LambdifiedModel(zd.plants.two_link_arm())
    ctrl = zd.zd_controller(arm, [[3, 4], [5, 6]])
    rows = _rows(str(ctrl))
    assert rows["commands"] == "evaluated numerically at every call"
    assert rows["coefficients"] == "(7, 12), (11, 30)"
    assert rows["lambdas"] == "(3, 4), (5, 6)"
