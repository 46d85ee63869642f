"""The symbolic work of a reference is bounded like that of a model (issue 22)."""

import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.symbolic.normalise import DERIVATIVE_NODES, derivative_size

t = sp.Symbol("t", real=True)


def _nodes(expr) -> int:
    return sum(1 for _ in sp.preorder_traversal(expr))


@pytest.mark.parametrize(
    "expr",
    [
        sp.Mul(*[sp.sin(k * t) for k in range(1, 6)]),
        sp.tan(t) ** 3,
        sp.exp(sp.sin(t) ** 2) / (1 + t**2),
        sp.atan(t) * sp.log(1 + t**2),
        sp.sqrt(1 + t**4) * sp.cosh(t) - t**7,
    ],
)
def test_derivative_size_is_not_below_the_derivative(expr):
    for _ in range(3):
        estimate = derivative_size(expr, t, cap=10**9)
        expr = sp.diff(expr, t)
        assert estimate >= _nodes(expr)


def test_derivative_size_stops_at_the_cap():
    product = sp.Mul(*[sp.sin(k * t) for k in range(1, 61)])
    assert derivative_size(product, t, cap=100) == 101
    assert derivative_size(sp.cos(3), t) == 0


@pytest.mark.parametrize(
    "path, order",
    [
        ("*".join(f"sin({k}*t)" for k in range(1, 61)), 4),
        ("*".join(f"cos({k}*t + 1)" for k in range(1, 12)), 3),
        (sp.Mul(*[sp.exp(sp.sin(k * t)) + t for k in range(1, 20)]), 2),
    ],
)
def test_a_path_too_large_to_differentiate_is_refused(path, order):
    with pytest.raises(zd.ExpressionError, match="too large to differentiate"):
        zd.reference(path, order)


def test_a_refused_path_names_the_fix():
    path = "*".join(f"sin({k}*t)" for k in range(1, 61))
    with pytest.raises(zd.ExpressionError) as info:
        zd.reference(path, 4)
    message = str(info.value)
    assert "lower order" in message and "smaller form" in message
    assert len(message) < 600  # the path is shown cut, not in full


def test_a_small_product_still_has_exact_derivatives():
    # sin(t) sin(2t) = (cos t - cos 3t)/2, so the 4th derivative is
    # (cos t - 81 cos 3t)/2 (by hand)
    ref = zd.reference("sin(t)*sin(2*t)", 4)
    for time in (0.0, 0.3, 2.0):
        out = np.asarray(ref.output(time, [], []), dtype=float)
        assert out[4] == pytest.approx((np.cos(time) - 81 * np.cos(3 * time)) / 2)


def test_the_budget_allows_the_paper_paths():
    for path in ("sin(0.1*pi*t)*cos(0.2*pi*t)", "sin(0.5*t)*exp(-t/5)"):
        assert zd.reference(path, 4).order == 4
    assert DERIVATIVE_NODES >= 1000
