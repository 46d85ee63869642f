"""Every public object pickles, and the copy behaves as the original (issue 22).

One test parametrised over plants, controllers, references, loops, designs,
observers, sampled controllers, compiled loops, responses and records: a
round trip through pickle, then the same short simulation (or evaluation) of
the original and of the copy gives identical arrays (or the copy compares
equal, for plain records). The expected values are the original's.
"""

import dataclasses
import pickle
import warnings

import control as ct
import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.digital import extended_observer

T = np.linspace(0, 0.5, 26)
PEND = zd.plants.pendulum()
ARM = zd.plants.two_link_arm()


def _quiet(build):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build()


def _ref():
    return zd.reference("0.2*sin(t)", 2)


def _loop_outputs(plant, ctrl, ref, backend="control"):
    loop = _quiet(lambda: zd.closed_loop(plant, ctrl, ref))
    return zd.simulate(loop, T, backend=backend).outputs


def _arm_outputs(plant, ctrl):
    ref = zd.reference(["0.1*sin(t)", "0.1*cos(t)"], 2)
    return _loop_outputs(plant, ctrl, ref)


# name -> (build, behaviour); behaviour(obj) gives arrays to compare
CASES = {
    "pendulum": (
        lambda: PEND,
        lambda p: _loop_outputs(p, zd.zd_controller(p, [2, 3]), _ref()),
    ),
    "flexible_joint": (
        zd.plants.flexible_joint,
        lambda p: (
            zd.simulate(
                _quiet(
                    lambda: zd.closed_loop(
                        p, zd.zd_controller(p, 10), zd.reference("sin(t)", 4)
                    )
                ),
                T,
                backend="control",
            ).outputs
        ),
    ),
    "two_link_arm": (
        lambda: ARM,
        lambda p: _arm_outputs(p, zd.zd_controller(p, [3, 3])),
    ),
    "plant_block": (
        lambda: zd.plant_block(PEND),
        lambda b: np.asarray(b.dynamics(0.0, [0.1, 0.2], [0.3]), dtype=float),
    ),
    "zd_controller": (
        lambda: zd.zd_controller(PEND, [2, 3]),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "zgd_controller": (
        lambda: zd.zgd_controller(PEND, [2, 3], eta=10.0),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "gd_controller": (
        lambda: zd.gd_controller(PEND, [2, 3], eta=10.0),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "regularized_zd_controller": (
        lambda: zd.regularized_zd_controller(PEND, [2, 3], epsilon=1e-3),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "pid_controller": (
        lambda: zd.pid_controller(PEND, 5.0, 1.0, 1.0),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "lqr_tracker": (
        lambda: zd.lqr_tracker(PEND),
        lambda c: _loop_outputs(PEND, c, _ref()),
    ),
    "mimo_zd_controller": (
        lambda: zd.zd_controller(ARM, [3, 3]),
        lambda c: _arm_outputs(ARM, c),
    ),
    "decentralized_pid": (
        lambda: zd.decentralized_pid(ARM, [5, 5], [1, 1], [1, 1]),
        lambda c: _arm_outputs(ARM, c),
    ),
    "mimo_lqr_tracker": (
        lambda: zd.mimo_lqr_tracker(ARM),
        lambda c: _arm_outputs(ARM, c),
    ),
    "reference": (
        _ref,
        lambda r: np.array([r.output(t, [], []) for t in T], dtype=float),
    ),
    "reference_of_two_paths": (
        lambda: zd.reference(["sin(t)", "cos(2*t)"], [1, 2]),
        lambda r: np.array([r.output(t, [], []) for t in T], dtype=float),
    ),
    "smooth_step": (
        lambda: zd.smooth_step(1.0, 2),
        lambda r: np.array([r.output(t, [], []) for t in T], dtype=float),
    ),
    "closed_loop": (
        lambda: _quiet(
            lambda: zd.closed_loop(PEND, zd.zd_controller(PEND, [2, 3]), _ref())
        ),
        lambda loop: np.vstack(
            [zd.simulate(loop, T, backend=b).outputs for b in ("control", "python")]
        ),
    ),
    "saturation": (
        lambda: zd.saturation(0.5),
        lambda s: np.array(
            [s.output(0.0, [], [u]) for u in (-2.0, 0.1, 3.0)], dtype=float
        ),
    ),
    "compiled_loop": (
        lambda: zd.compile_loop(
            _quiet(
                lambda: zd.closed_loop(PEND, zd.zd_controller(PEND, [2, 3]), _ref())
            ),
            backend="python",
        ),
        lambda c: c.simulate(T, [0.1, 0.0]).outputs,
    ),
    "continuous_observer": (
        lambda: extended_observer(zd.plants.flexible_joint()),
        lambda o: (
            ct.input_output_response(
                o, T, np.vstack([np.sin(T), np.cos(T), 0 * T + 0.1])
            ).outputs
        ),
    ),
    "sampled_observer": (
        lambda: extended_observer(zd.plants.flexible_joint(), dt=0.02),
        lambda o: (
            ct.input_output_response(
                o, T[::1], np.vstack([np.sin(T), np.cos(T), 0 * T + 0.1])
            ).outputs
        ),
    ),
    "sampled_controller": (
        lambda: zd.sampled(zd.zd_controller(PEND, [2, 3]), 0.02),
        lambda s: zd.simulate_sampled(PEND, s, _ref(), 0.02, T).outputs,
    ),
    "response": (
        lambda: zd.simulate(
            _quiet(
                lambda: zd.closed_loop(PEND, zd.zd_controller(PEND, [2, 3]), _ref())
            ),
            T,
        ),
        lambda r: np.vstack([r.time, r.outputs, r.states]),
    ),
    "sampled_response": (
        lambda: zd.simulate_sampled(
            PEND, zd.zd_controller(PEND, [2, 3]), _ref(), 0.02, T
        ),
        lambda r: np.vstack([r.time, r.outputs]),
    ),
}

RECORDS = {
    "zd_design": lambda: zd.zd_design(PEND, [2, 3]),
    "mimo_design": lambda: zd.zd_design(ARM, [[3, 4], [5, 6]]),
    "vector_relative_degree": lambda: zd.vector_relative_degree(ARM),
    "zero_dynamics": lambda: zd.zero_dynamics(zd.plants.flexible_joint()),
    "tracking_metrics": lambda: zd.tracking_metrics(CASES["response"][0]()),
    "scenario": lambda: zd.Scenario("s", "sin(t)", 1.0, plant_params={"m": 2.0}),
    "linkage": lambda: zd.linkage_of(zd.plants.flexible_joint()),
}


def _round_trip(obj):
    return pickle.loads(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_public_object_pickles_and_behaves_the_same(name):
    build, behaviour = CASES[name]
    original = _quiet(build)
    copy = _round_trip(original)
    assert type(copy) is type(original)
    expected = _quiet(lambda: behaviour(original))
    assert np.all(np.isfinite(expected))
    np.testing.assert_array_equal(_quiet(lambda: behaviour(copy)), expected)


@pytest.mark.parametrize("name", sorted(RECORDS))
def test_every_public_record_pickles_equal(name):
    original = _quiet(RECORDS[name])
    copy = _round_trip(original)
    assert type(copy) is type(original)
    assert repr(copy) == repr(original)
    for field in dataclasses.fields(original):
        np.testing.assert_equal(
            getattr(copy, field.name), getattr(original, field.name), err_msg=field.name
        )


def test_a_response_keeps_its_outcome_and_info():
    resp = CASES["response"][0]()
    copy = _round_trip(resp)
    assert copy.outcome == resp.outcome and copy.info == resp.info
    assert copy.output_labels == resp.output_labels
