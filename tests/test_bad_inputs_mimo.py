"""Bad inputs to the MIMO layer: typed errors with messages naming the fix."""

import math

import control as ct
import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.exceptions import (
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    ExpressionError,
    ModelError,
    ReferenceSignalError,
    RelativeDegreeError,
)

ARM = zd.plants.two_link_arm()
TWO = dict(states=["x1", "x2"], f=[0, 0], g=[[1, 0], [0, 1]], h=["x1", "x2"])
REF2 = zd.reference(["sin(t)", "cos(t)"], 2)
ZD_ARM = zd.zd_controller(ARM, 5)


def model(**changes):
    kwargs = {**TWO, **changes}
    return lambda: zd.AffineSystem(**kwargs)


CASES = {
    "outputs count": (model(outputs=["a"]), ModelError, "2 output(s) but 1 output"),
    "outputs duplicate": (model(outputs=["a", "a"]), ModelError, "duplicate output"),
    "outputs not str": (model(outputs=["a", 3]), ArgumentTypeError, "non-empty str"),
    "outputs a string": (model(outputs="ab"), ArgumentTypeError, "outputs must be"),
    "output and outputs": (
        model(output="z", outputs=["a", "b"]),
        ModelError,
        "not both",
    ),
    "output for two": (model(output="z"), ModelError, "pass outputs="),
    "output is input": (
        model(outputs=["u[0]", "b"]),
        ModelError,
        "also an input name",
    ),
    "state named like output": (
        model(outputs=["x2", "b"]),
        ModelError,
        "has the name of the output",
    ),
    "h list of one": (model(h=["x1"]), ExpressionError, "matrix or sequence"),
    "h unknown name": (model(h=["x1", "q"]), ExpressionError, "unknown name 'q'"),
    "relative_degree on MIMO": (
        lambda: ARM.relative_degree(),
        ModelError,
        "use vector_relative_degree",
    ),
    "lie_f on MIMO": (lambda: ARM.lie_f(1), ModelError, "2 outputs"),
    "fewer inputs than outputs": (
        lambda: zd.AffineSystem(
            ["x1", "x2"], [0, 0], [1, 1], ["x1", "x2"]
        ).vector_relative_degree(),
        DesignError,
        "cannot be assigned independently",
    ),
    "output without relative degree": (
        lambda: zd.AffineSystem(
            ["x1", "x2", "x3"], [0, 0, 0], [[1, 0], [0, 1], [0, 0]], ["x1", "x3"]
        ).vector_relative_degree(),
        RelativeDegreeError,
        "output 2 (y2 = x3)",
    ),
    "rank deficient everywhere": (
        lambda: zd.AffineSystem(
            ["x1", "x2"], [0, 0], [[1, 1], [1, 1]], ["x1", "x2"]
        ).vector_relative_degree(),
        RelativeDegreeError,
        "rank 1 < 2 at every sampled state",
    ),
    "vrd of a string": (
        lambda: zd.vector_relative_degree("arm"),
        ArgumentTypeError,
        "AffineSystem",
    ),
    "too many lambda groups": (
        lambda: zd.zd_controller(ARM, [[1, 2], [1, 2], [1, 2]]),
        DesignError,
        "3 lambda group(s) for 2 outputs",
    ),
    "wrong lambdas in a group": (
        lambda: zd.zd_controller(ARM, [[1, 2, 3], [1, 2]]),
        DesignError,
        "got 3 lambda(s)",
    ),
    "lambdas string": (
        lambda: zd.zd_controller(ARM, "5"),
        ArgumentTypeError,
        "one sequence per output",
    ),
    "lambdas None": (
        lambda: zd.zgd_controller(ARM, None, eta=1.0),
        ArgumentTypeError,
        "one sequence per output",
    ),
    "lambda negative": (
        lambda: zd.zd_controller(ARM, [[1, -2], [1, 2]]),
        DesignError,
        "> 0",
    ),
    "lambda nan": (
        lambda: zd.zd_controller(ARM, [[1, math.nan], [1, 2]]),
        DesignError,
        "finite",
    ),
    "lambda in group a string": (
        lambda: zd.mimo_design(ARM, [[1, "2"], [1, 2]]),
        ArgumentTypeError,
        "real number",
    ),
    "eta negative": (
        lambda: zd.zgd_controller(ARM, 5, eta=-1.0),
        DesignError,
        "eta must be finite and > 0",
    ),
    "u0 wrong length": (
        lambda: zd.zgd_controller(ARM, 5, eta=1.0, u0=[0, 0, 0]),
        ArgumentError,
        "u0 needs one value or 2",
    ),
    "u0 nan": (
        lambda: zd.zgd_controller(ARM, 5, eta=1.0, u0=[0, math.nan]),
        ArgumentError,
        "NaN",
    ),
    "tol negative": (
        lambda: zd.zd_controller(ARM, 5, tol=-1.0),
        ArgumentError,
        "tol",
    ),
    "name not str": (
        lambda: zd.zd_controller(ARM, 5, name=3),
        ArgumentTypeError,
        "name must be",
    ),
    "reference list of one": (
        lambda: zd.reference(["sin(t)"], 2),
        ReferenceSignalError,
        "at least two",
    ),
    "reference orders mismatch": (
        lambda: zd.reference(["sin(t)", "t"], [1, 2, 3]),
        ReferenceSignalError,
        "2 paths but 3 orders",
    ),
    "reference negative order": (
        lambda: zd.reference(["sin(t)", "t"], [1, -1]),
        ArgumentError,
        "order",
    ),
    "reference free symbol": (
        lambda: zd.reference(["sin(t)", "a*t"], 2),
        ReferenceSignalError,
        "free symbols ['a']",
    ),
    "loop with a SISO reference": (
        lambda: zd.closed_loop(ARM, ZD_ARM, zd.reference("sin(t)", 2)),
        ModelError,
        "zd.reference([path1, ..., path2], orders)",
    ),
    "loop actuator of one input": (
        lambda: zd.closed_loop(ARM, ZD_ARM, REF2, actuator=ct.ss([], [], [], 1.0)),
        ArgumentTypeError,
        "one input and one output per plant input (2",
    ),
    "loop controller missing inputs": (
        lambda: zd.closed_loop(
            ARM, ct.ss([], [], [], [[1.0]], inputs="e1", outputs="tau1"), REF2
        ),
        ModelError,
        "missing ['tau2']",
    ),
    "loop controller unknown input": (
        lambda: zd.closed_loop(
            ARM,
            ct.ss([], [], [], np.ones((2, 1)), inputs="w", outputs=["tau1", "tau2"]),
            REF2,
        ),
        ModelError,
        "controller input 'w'",
    ),
    "loop unknown param": (
        lambda: zd.closed_loop(ARM, ZD_ARM, REF2, params={"mass": 2.0}),
        ArgumentError,
        "mass",
    ),
    "zero dynamics at wrong length": (
        lambda: zd.plants.pendubot().zero_dynamics(at=[0, 0]),
        ArgumentError,
        "at needs 4 entries",
    ),
    "zero dynamics not an equilibrium": (
        lambda: zd.plants.pendubot().zero_dynamics(at=[0, 0.3, 0, 0]),
        ArgumentError,
        "not an equilibrium",
    ),
    "zero dynamics at nan": (
        lambda: zd.plants.pendubot().zero_dynamics(at=[0, math.nan, 0, 0]),
        ArgumentError,
        "NaN",
    ),
    "flexible arm links": (
        lambda: zd.plants.flexible_joint_arm(links=3),
        ArgumentError,
        "links=2 only",
    ),
    "flexible arm links float": (
        lambda: zd.plants.flexible_joint_arm(links=2.0),
        ArgumentTypeError,
        "links",
    ),
    "arm unknown param": (
        lambda: zd.plants.two_link_arm(params={"mass": 1.0}),
        ArgumentError,
        "mass",
    ),
    "arm nan param": (
        lambda: zd.plants.two_link_arm(params={"m1": math.nan}),
        ArgumentError,
        "m1",
    ),
    "pendubot string param": (
        lambda: zd.plants.pendubot(params={"g": "9.81"}),
        ArgumentTypeError,
        "g",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input(case):
    call, kind, fragment = CASES[case]
    with pytest.raises(kind) as info:
        call()
    assert issubclass(kind, zd.ZDControlError)
    assert fragment in str(info.value), str(info.value)


def test_catalogue_size():
    assert len(CASES) >= 25


PID_CASES = {
    "lqr on SISO with internal dynamics": (
        lambda: zd.mimo_lqr_tracker(zd.plants.pendubot()),
        DesignError,
        "sum(r_i) = n",
    ),
    "lqr not square": (
        lambda: zd.mimo_lqr_tracker(
            zd.AffineSystem(["x"], ["-x"], [[1, 2]], "x", inputs=["a", "b"])
        ),
        DesignError,
        "as many inputs as outputs",
    ),
    "lqr Q shape": (
        lambda: zd.mimo_lqr_tracker(
            ARM, Q=np.eye(3), xeq=[-1.5707963267948966, 0, 0, 0]
        ),
        DesignError,
        "Q must be 4 x 4",
    ),
    "lqr not an equilibrium": (
        lambda: zd.mimo_lqr_tracker(ARM, xeq=[0, 0, 1, 0]),
        DesignError,
        "not an equilibrium",
    ),
    "pid not square": (
        lambda: zd.decentralized_pid(
            zd.AffineSystem(["x"], ["-x"], [[1, 2]], "x", inputs=["a", "b"]), 1, 1, 1
        ),
        DesignError,
        "as many inputs as outputs",
    ),
    "pid tuning for two outputs": (
        lambda: zd.pid_controller(ARM),
        DesignError,
        "PID tuning for several outputs",
    ),
    "pid gain count": (
        lambda: zd.decentralized_pid(ARM, [1, 2, 3], 1, 1),
        ArgumentError,
        "one per joint",
    ),
    "pid negative gain": (
        lambda: zd.decentralized_pid(ARM, 1, -1, 1),
        ArgumentError,
        "ki must be one gain >= 0",
    ),
    "pid tf zero": (
        lambda: zd.decentralized_pid(ARM, 1, 1, 1, tf=0.0),
        ArgumentError,
        "tf",
    ),
    "pid string gain": (
        lambda: zd.decentralized_pid(ARM, "1", 1, 1),
        ArgumentTypeError,
        "kp",
    ),
}


@pytest.mark.parametrize("case", sorted(PID_CASES))
def test_bad_pid_input(case):
    call, kind, fragment = PID_CASES[case]
    with pytest.raises(kind) as info:
        call()
    assert fragment in str(info.value), str(info.value)
