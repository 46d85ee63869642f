"""python-control blocks that return malformed values: a clear SimulationError.

A user's ``ct.nlsys`` whose update or output function returns the wrong
number of values, complex values or strings runs on the python-control
backend (the fallback of ``backend="auto"``); the error names what was
returned and the fix, instead of scipy's or numpy's raw error, or (complex
values) a silently dropped imaginary part.
"""

import control as ct
import numpy as np
import pytest

import zdcontrol as zd

T = np.linspace(0, 1, 11)


def _block(update, output=None, name="user"):
    return ct.nlsys(update, output, inputs=1, outputs=2, states=2, name=name)


@pytest.mark.parametrize(
    "update, fragment",
    [
        (lambda t, x, u, p: np.array([1.0, 2.0, 3.0]), "has 3 values where 2"),
        (lambda t, x, u, p: np.array([1.0]), "has 1 values where 2"),
        (lambda t, x, u, p: np.array([1j, 0.0]), "complex values"),
        (lambda t, x, u, p: "ab", "non-real"),
        (lambda t, x, u, p: np.array([True, False]), "non-real"),
    ],
)
@pytest.mark.parametrize("backend", ["control", "auto"])
def test_a_malformed_update_function(update, fragment, backend):
    with pytest.raises(zd.SimulationError, match=fragment) as info:
        zd.simulate(_block(update), T, backend=backend)
    assert "one real number per state" in str(info.value)
    assert info.value.t == 0.0


def test_a_malformed_output_function():
    block = _block(lambda t, x, u, p: -x, lambda t, x, u, p: np.ones(3))
    with pytest.raises(zd.SimulationError, match="output has 3 values where 2"):
        zd.simulate(block, T, backend="control")


def test_the_same_error_from_simulate_many():
    block = _block(lambda t, x, u, p: np.ones(3))
    with pytest.raises(zd.SimulationError, match="has 3 values where 2"):
        zd.simulate_many(block, T, [[0, 0], [1, 1]], backend="control", progress=False)


def test_a_well_formed_block_gives_its_solution():
    # x' = -x from x0 = (1, 2): x(t) = x0 exp(-t)
    block = _block(lambda t, x, u, p: -x)
    resp = zd.simulate(block, T, initial_state=[1.0, 2.0], backend="control")
    np.testing.assert_allclose(resp.states, np.outer([1.0, 2.0], np.exp(-T)), rtol=1e-6)
