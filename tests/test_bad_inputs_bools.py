"""A boolean hidden in a list of numbers is refused everywhere, not read as 0/1.

``np.asarray([True, 0.0])`` is a float array ``[1., 0.]``: a flag typed where a
number belongs would silently become 1.0. Every array argument goes through
:func:`zdcontrol.base.validation.check_real_array`, which refuses it.
"""

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.base.validation import check_real_array, has_bool


@pytest.fixture(scope="module")
def plant():
    return zd.plants.flexible_joint()


@pytest.mark.parametrize(
    "value",
    [
        [True, 0.0],
        (0.0, False),
        [[0.0, 1.0], [np.True_, 0.0]],
        np.array([1, True], dtype=object),
    ],
    ids=["list", "tuple", "nested", "object-array"],
)
def test_check_real_array_refuses_a_hidden_boolean(value):
    assert has_bool(value)
    with pytest.raises(zd.ArgumentTypeError, match="not booleans"):
        check_real_array(value, "x")


def test_numbers_pass_unchanged():
    np.testing.assert_array_equal(check_real_array([1, 0.5], "x"), [1.0, 0.5])
    assert not has_bool(np.zeros(3)) and not has_bool([1, 2.0])


CALLS = {
    "jacobians xeq": lambda p: p.jacobians(xeq=[True, 0.0, 0.0, 0.0]),
    "lqr Q": lambda p: zd.lqr_tracker(
        p, Q=np.array([1.0, 1.0, True, 1.0], dtype=object)
    ),
    "zero dynamics at": lambda p: p.zero_dynamics(at=[False, 0.0, 0.0, 0.0]),
    "convergence_time time": lambda p: zd.convergence_time(
        [0.0, True, 2.0], [0.3, 0.2, 0.1], 0.15
    ),
}


@pytest.mark.parametrize("call", CALLS.values(), ids=CALLS.keys())
def test_public_calls_refuse_a_hidden_boolean(plant, call):
    with pytest.raises(zd.ArgumentTypeError, match="not booleans"):
        call(plant)
