"""Paths outside the output's range are warned about when the loop is built.

The expected first times are solved by hand: sin(t) < 0 first after t = pi;
sin(0.1 pi t) cos(0.2 pi t) (the paper's y2d,s1) first after t = 2.5, where
cos(0.2 pi t) changes sign; 1.5 sin(t) > 1 first after t = asin(2/3).
"""

from __future__ import annotations

import math
import re
import warnings

import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.blocks.ranges import HORIZON, SAMPLES, output_bounds

STEP = HORIZON / (SAMPLES - 1)


def _loop_warnings(output, path):
    plant = zd.plants.flexible_joint(output=output)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zgd_controller(plant, 5, eta=1e3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        zd.closed_loop(plant, ctrl, zd.reference(path, ctrl.design.degree))
    return [w for w in caught if issubclass(w.category, zd.PathRangeWarning)]


def _first_time(message: str) -> float:
    return float(re.search(r"at t = ([0-9.e+-]+) s", message).group(1))


@pytest.mark.parametrize(
    ("path", "first"),
    [("0.5*sin(t)", math.pi), ("sin(0.1*pi*t)*cos(0.2*pi*t)", 2.5)],
)
def test_nonlinear_output_warns_where_the_path_goes_negative(path, first):
    caught = _loop_warnings("nonlinear", path)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "is below 0" in message and "x1**2 + x3**2" in message
    assert first < _first_time(message) <= first + STEP + 1e-9
    assert "Shift or scale the path" in message


def test_feasible_paths_and_linear_outputs_are_quiet():
    assert _loop_warnings("nonlinear", "0.5 + 0.25*sin(t)") == []
    assert _loop_warnings("linear", "5*sin(t) - 10") == []


def test_bounded_output_warns_above_its_upper_bound():
    caught = _loop_warnings("sin(x1)", "1.5*sin(t)")
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "is above 1" in message
    first = math.asin(2 / 3)
    assert first < _first_time(message) <= first + STEP + 1e-9


def test_output_bounds_are_valid_enclosures():
    x, y = sp.symbols("x y", real=True)
    # hand bounds: each term bounded, the sum of the bounds
    assert output_bounds(x**2 + y**2) == (0.0, math.inf)
    assert output_bounds(x**2 + (y - 1) ** 2) == (0.0, math.inf)
    assert output_bounds(3 - 2 * sp.cos(x)) == (1.0, 5.0)
    assert output_bounds(sp.exp(x) - 1) == (-1.0, math.inf)
    assert output_bounds(-(x**2) + 4) == (-math.inf, 4.0)
    assert output_bounds(x * y) == (-math.inf, math.inf)
    # a bound is an enclosure: the expression at sample points respects it
    for expr in (x**2 + (y - 1) ** 2, 3 - 2 * sp.cos(x), sp.exp(x) - 1, 4 - x**2):
        lo, hi = output_bounds(expr)
        for a in (-2.0, -0.5, 0.0, 0.7, 3.0):
            value = float(expr.subs({x: a, y: a / 2}))
            assert lo <= value <= hi


def test_two_outputs_are_checked_per_output():
    plant = zd.plants.two_link_arm()
    ctrl = zd.zd_controller(plant, [[3, 4], [5, 6]])
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.PathRangeWarning)
        zd.closed_loop(plant, ctrl, zd.reference(["sin(t)", "5*cos(t)"], 2))
