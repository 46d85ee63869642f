"""Bad inputs to the design, loop and metrics API: typed errors, helpful messages.

Each case is (call, exception class, message fragment); the class is a
ZDControlError subclass and the fragment names the problem or the fix.
"""

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol import (
    ArgumentError,
    ArgumentTypeError,
    DesignError,
    ExpressionError,
    ModelError,
)
from zdcontrol.blocks.loop import plant_block
from zdcontrol.plants import flexible_joint
from zdcontrol.symbolic.iosys import Guard

FJ = flexible_joint()
NAN, INF = float("nan"), float("inf")
X1, X2 = sp.symbols("x1 x2", real=True)
TWO_OUTPUTS = zd.AffineSystem([X1, X2], [X2, 0], [0, 1], [X1, X2])
REF = zd.reference("sin(t)", 4)
ZD = zd.zd_controller(FJ, 10)
DESIGN = zd.zd_design(FJ, 10)
XI = sp.Symbol("xi", real=True)
T = np.linspace(0, 1, 11)
RESP = ct.TimeResponseData(
    T, np.vstack([np.exp(-T), 0 * T]), output_labels=["e", "u"], issiso=False
)
NAN_RESP = ct.TimeResponseData(
    T,
    np.vstack([np.r_[T[:5], [NAN] * 6], 0 * T]),
    output_labels=["e", "u"],
    issiso=False,
)


def block(law, **kw):
    return lambda: zd.controller_block(DESIGN, law, **kw)


CASES = {
    # zd_design / zd_controller: lambdas
    "lambdas string": (
        lambda: zd.zd_design(FJ, "55"),
        ArgumentTypeError,
        "not a string",
    ),
    "lambdas bool": (lambda: zd.zd_design(FJ, True), ArgumentTypeError, "got bool"),
    "lambda bool inside": (
        lambda: zd.zd_design(FJ, [1, True, 1, 1]),
        ArgumentTypeError,
        "real number",
    ),
    "lambdas nan": (lambda: zd.zd_design(FJ, NAN), DesignError, "finite and > 0"),
    "lambdas inf": (lambda: zd.zd_design(FJ, INF), DesignError, "finite and > 0"),
    "lambdas complex": (lambda: zd.zd_design(FJ, 1 + 2j), ArgumentTypeError, "complex"),
    "lambdas count": (lambda: zd.zd_design(FJ, [1, 2]), DesignError, "got 2 lambda"),
    "lambdas empty": (lambda: zd.zd_design(FJ, []), DesignError, "got 0 lambda"),
    "lambdas None": (lambda: zd.zd_design(FJ, None), ArgumentTypeError, "NoneType"),
    "lambdas dict": (lambda: zd.zd_design(FJ, {1: 2}), ArgumentTypeError, "dict"),
    "lambdas nested": (
        lambda: zd.zd_design(FJ, [[1, 2], [3, 4]]),
        ArgumentTypeError,
        "list",
    ),
    "lambdas complex array": (
        lambda: zd.zd_design(FJ, np.ones(4, dtype=complex)),
        ArgumentTypeError,
        "complex",
    ),
    "lambda zero": (lambda: zd.zd_design(FJ, [1, 1, 0, 1]), DesignError, "> 0"),
    "system string": (
        lambda: zd.zd_design("plant", 1),
        ArgumentTypeError,
        "AffineSystem",
    ),
    "fewer inputs than outputs": (
        lambda: zd.zd_design(TWO_OUTPUTS, 1),
        DesignError,
        "only 1 input(s)",
    ),
    "order bool": (lambda: zd.zd_design(FJ, 1, order=True), ArgumentTypeError, "order"),
    "order float": (
        lambda: zd.zd_design(FJ, 1, order=5.0),
        ArgumentTypeError,
        "integer",
    ),
    "order low": (
        lambda: zd.zd_design(FJ, 1, order=3),
        DesignError,
        "below the relative",
    ),
    "order lambdas": (
        lambda: zd.zd_design(FJ, [1, 2, 3, 4], order=5),
        DesignError,
        "order 5",
    ),
    "zd lambdas string": (
        lambda: zd.zd_controller(FJ, "55"),
        ArgumentTypeError,
        "string",
    ),
    "zd lambda negative": (lambda: zd.zd_controller(FJ, -1.0), DesignError, "> 0"),
    "zd tol nan": (lambda: zd.zd_controller(FJ, 1, tol=NAN), ArgumentError, "tol"),
    "zd tol negative": (
        lambda: zd.zd_controller(FJ, 1, tol=-1),
        ArgumentError,
        "tol must be >",
    ),
    "zd tol string": (
        lambda: zd.zd_controller(FJ, 1, tol="1e-6"),
        ArgumentTypeError,
        "tol",
    ),
    "zd umax zero": (lambda: zd.zd_controller(FJ, 1, umax=0), ArgumentError, "umax"),
    "zd umax nan": (lambda: zd.zd_controller(FJ, 1, umax=NAN), ArgumentError, "umax"),
    "zd name int": (lambda: zd.zd_controller(FJ, 1, name=5), ArgumentTypeError, "name"),
    # zgd / gd
    "zgd eta nan": (
        lambda: zd.zgd_controller(FJ, 1, NAN),
        DesignError,
        "eta must be finite",
    ),
    "zgd eta inf": (
        lambda: zd.zgd_controller(FJ, 1, INF),
        DesignError,
        "eta must be finite",
    ),
    "zgd eta zero": (
        lambda: zd.zgd_controller(FJ, 1, 0),
        DesignError,
        "eta must be finite",
    ),
    "zgd eta complex": (lambda: zd.zgd_controller(FJ, 1, 1j), ArgumentTypeError, "eta"),
    "zgd eta string": (lambda: zd.zgd_controller(FJ, 1, "1"), ArgumentTypeError, "eta"),
    "zgd eta bool": (lambda: zd.zgd_controller(FJ, 1, True), ArgumentTypeError, "eta"),
    "zgd eta int64": (
        lambda: zd.zgd_controller(FJ, np.int64(5), np.int64(-1)),
        DesignError,
        "eta",
    ),
    "zgd u0 None": (
        lambda: zd.zgd_controller(FJ, 1, 1.0, u0=None),
        ArgumentTypeError,
        "u0",
    ),
    "zgd u0 nan": (lambda: zd.zgd_controller(FJ, 1, 1.0, u0=NAN), ArgumentError, "u0"),
    "gd eta negative": (lambda: zd.gd_controller(FJ, 1, -1.0), DesignError, "eta"),
    "gd u0 string": (
        lambda: zd.gd_controller(FJ, 1, 1.0, u0="0"),
        ArgumentTypeError,
        "u0",
    ),
    "gd lambdas string": (
        lambda: zd.gd_controller(FJ, "10", 1.0),
        ArgumentTypeError,
        "string",
    ),
    # controller_block
    "block design": (
        lambda: zd.controller_block(FJ, X1),
        ArgumentTypeError,
        "ZDDesign",
    ),
    "block law string": (block("x1 + yd0"), ArgumentTypeError, "string"),
    "block law complex": (block(sp.I * X1), ExpressionError, "imaginary unit"),
    "block law oo": (block(sp.oo), ExpressionError, "infinite value"),
    "block law relational": (
        block(sp.Eq(X1, 0)),
        ExpressionError,
        "relation or boolean",
    ),
    "block law list": (block([1, 2]), ArgumentTypeError, "sympy expression"),
    "block stray symbol": (block(sp.Symbol("k") * X1), ModelError, "cannot read"),
    "block count": (block(XI, states=[XI]), ModelError, "one d/dt"),
    "block state type": (
        block(X1, states=["xi"], dynamics=[X1]),
        ArgumentTypeError,
        "symbols",
    ),
    "block states string": (
        block(X1, states="xi", dynamics=[X1]),
        ArgumentTypeError,
        "sequence",
    ),
    "block dynamics string": (
        block(XI, states=[XI], dynamics=["x1"]),
        ArgumentTypeError,
        "string",
    ),
    "block state clash": (
        block(X1, states=[sp.Symbol("x1", real=True)], dynamics=[0]),
        ModelError,
        "clash",
    ),
    "block states repeated": (
        block(XI, states=[XI, XI], dynamics=[0, 0]),
        ModelError,
        "not distinct",
    ),
    "block x0 name": (
        block(XI, states=[XI], dynamics=[0], x0={"u": 1.0}),
        ArgumentError,
        "unknown name 'u'",
    ),
    "block x0 nan": (
        block(XI, states=[XI], dynamics=[0], x0={"xi": NAN}),
        ArgumentError,
        "xi",
    ),
    "block guards": (block(X1, guards=[1e-6]), ArgumentTypeError, "Guard"),
    "block guard stray": (
        block(X1, guards=[Guard(sp.Symbol("q"), 1e-6, "q")]),
        ModelError,
        "a guard uses",
    ),
    "block kind": (block(X1, kind=3), ArgumentTypeError, "kind"),
    "block name": (block(X1, name=""), ArgumentTypeError, "name"),
    "block settings": (block(X1, settings={"eta": "1"}), ArgumentTypeError, "settings"),
    "block state names": (
        block(XI, states=[XI], dynamics=[0], state_names=["a", "b"]),
        ArgumentTypeError,
        "state_names",
    ),
    # closed_loop
    "loop params unknown": (
        lambda: zd.closed_loop(FJ, ZD, REF, params={"Ks": 1.0}),
        ArgumentError,
        "'Ks'",
    ),
    "loop params nan": (
        lambda: zd.closed_loop(FJ, ZD, REF, params={"K_s": NAN}),
        ArgumentError,
        "K_s",
    ),
    "loop params string value": (
        lambda: zd.closed_loop(FJ, ZD, REF, params={"K_s": "1"}),
        ArgumentTypeError,
        "K_s",
    ),
    "loop params block plant": (
        lambda: zd.closed_loop(FJ.to_iosys(), ZD, REF, params={"K_s": 1.0}),
        ArgumentError,
        "simulate()",
    ),
    "loop disturbance": (
        lambda: zd.closed_loop(FJ, ZD, REF, disturbance="yes"),
        ArgumentTypeError,
        "disturbance",
    ),
    "loop noise": (
        lambda: zd.closed_loop(FJ, ZD, REF, noise=1),
        ArgumentTypeError,
        "noise",
    ),
    "loop actuator": (
        lambda: zd.closed_loop(FJ, ZD, REF, actuator=ct.ss([], [], [], np.eye(2))),
        ArgumentTypeError,
        "single-input",
    ),
    "loop controller": (
        lambda: zd.closed_loop(FJ, "zd", REF),
        ArgumentTypeError,
        "controller",
    ),
    "loop plant": (lambda: zd.closed_loop("fj", ZD, REF), ArgumentTypeError, "plant"),
    "loop error_sign": (
        lambda: zd.closed_loop(FJ, ZD, REF, error_sign=2),
        ArgumentError,
        "error_sign",
    ),
    "loop error_sign bool": (
        lambda: zd.closed_loop(FJ, ZD, REF, error_sign=True),
        ArgumentError,
        "error_sign",
    ),
    "loop reference": (
        lambda: zd.closed_loop(FJ, ZD, ct.ss([], [], [], 1, outputs=["r"], name="r")),
        ModelError,
        "no output yd[0]",
    ),
    "loop controller output": (
        lambda: zd.closed_loop(FJ, ct.ss([], [], [], 1, inputs="e", outputs="v"), REF),
        ModelError,
        "no output u",
    ),
    "loop unknown input": (
        lambda: zd.closed_loop(FJ, ct.ss([], [], [], 1, inputs="z", outputs="u"), REF),
        ModelError,
        "matches no plant output",
    ),
    "loop name": (
        lambda: zd.closed_loop(FJ, ZD, REF, name=3),
        ArgumentTypeError,
        "name",
    ),
    "loop short reference": (
        lambda: zd.closed_loop(FJ, ZD, zd.reference("sin(t)", 2)),
        ModelError,
        "yd[4]",
    ),
    # lqr_tracker
    "lqr Q shape": (
        lambda: zd.lqr_tracker(FJ, Q=np.eye(4)),
        DesignError,
        "Q must be 5 x 5",
    ),
    "lqr Q nan": (
        lambda: zd.lqr_tracker(FJ, Q=np.full((5, 5), NAN)),
        ArgumentError,
        "NaN",
    ),
    "lqr Q string": (lambda: zd.lqr_tracker(FJ, Q="eye"), ArgumentTypeError, "Q"),
    "lqr Q indefinite": (
        lambda: zd.lqr_tracker(FJ, Q=-np.eye(5)),
        DesignError,
        "semidefinite",
    ),
    "lqr R negative": (
        lambda: zd.lqr_tracker(FJ, R=-1.0),
        DesignError,
        "R must be a positive",
    ),
    "lqr R shape": (lambda: zd.lqr_tracker(FJ, R=np.eye(2)), DesignError, "R must be"),
    "lqr Q not symmetric": (
        lambda: zd.lqr_tracker(FJ, Q=np.eye(5) + 1e-9 * np.eye(5, k=1)),
        DesignError,
        "Q must be symmetric, but its largest |Q - Q^T| is 1e-09: pass (Q + Q.T) / 2",
    ),
    "lqr R not symmetric": (
        lambda: zd.lqr_tracker(
            zd.plants.two_link_arm(), R=np.array([[1.0, 0.1], [0.0, 1.0]])
        ),
        DesignError,
        "R must be symmetric, but its largest |R - R^T| is 0.1: pass (R + R.T) / 2",
    ),
    "lqr feedforward none": (
        lambda: zd.lqr_tracker(FJ, feedforward="none"),
        DesignError,
        'feedforward="none" cannot track: with x_ref = xeq and u_ref = ueq the LQR '
        "never reads yd",
    ),
    "lqr feedforward": (
        lambda: zd.lqr_tracker(FJ, feedforward="flatt"),
        ArgumentError,
        "unknown feedforward",
    ),
    "lqr integral_action": (
        lambda: zd.lqr_tracker(FJ, integral_action="yes"),
        ArgumentTypeError,
        "integral_action",
    ),
    "lqr xeq length": (
        lambda: zd.lqr_tracker(FJ, xeq=[0, 0]),
        DesignError,
        "4 state values",
    ),
    "lqr xeq nan": (
        lambda: zd.lqr_tracker(FJ, xeq=[NAN, 0, 0, 0]),
        ArgumentError,
        "xeq",
    ),
    "lqr not equilibrium": (
        lambda: zd.lqr_tracker(FJ, xeq=[0.5, 0, 0, 0]),
        DesignError,
        "not an equilibrium",
    ),
    "lqr name": (lambda: zd.lqr_tracker(FJ, name=None), ArgumentTypeError, "name"),
    # pid_controller
    "pid pm high": (
        lambda: zd.pid_controller(FJ, phase_margin=95),
        ArgumentError,
        "phase_margin",
    ),
    "pid pm nan": (
        lambda: zd.pid_controller(FJ, phase_margin=NAN),
        ArgumentError,
        "phase_margin",
    ),
    "pid pm string": (
        lambda: zd.pid_controller(FJ, phase_margin="60"),
        ArgumentTypeError,
        "phase_margin",
    ),
    "pid kp negative": (
        lambda: zd.pid_controller(FJ, kp=-1, ki=1, kd=0),
        ArgumentError,
        "kp must be >= 0",
    ),
    "pid kp string": (
        lambda: zd.pid_controller(FJ, kp="1", ki=1, kd=0),
        ArgumentTypeError,
        "kp",
    ),
    "pid ki nan": (
        lambda: zd.pid_controller(FJ, kp=1, ki=NAN, kd=0),
        ArgumentError,
        "ki",
    ),
    "pid tf zero": (
        lambda: zd.pid_controller(FJ, kp=1, ki=1, kd=1, tf=0),
        ArgumentError,
        "tf",
    ),
    "pid crossover negative": (
        lambda: zd.pid_controller(FJ, crossover=-1),
        ArgumentError,
        "crossover",
    ),
    "pid crossover nan": (
        lambda: zd.pid_controller(FJ, crossover=NAN),
        ArgumentError,
        "crossover",
    ),
    "pid gain margin": (
        lambda: zd.pid_controller(FJ, gain_margin=0.5),
        ArgumentError,
        "gain_margin",
    ),
    "pid N": (lambda: zd.pid_controller(FJ, N=0), ArgumentError, "N must be >"),
    "pid ratio": (
        lambda: zd.pid_controller(FJ, ti_td_ratio=NAN),
        ArgumentError,
        "ti_td_ratio",
    ),
    "pid partial gains": (
        lambda: zd.pid_controller(FJ, kp=1.0),
        DesignError,
        "all of kp",
    ),
    "pid out of reach": (
        lambda: zd.pid_controller(FJ, crossover=1e3),
        DesignError,
        "phase margin",
    ),
    # linearize / operating_point / plant_block
    "linearize xeq nan": (
        lambda: zd.linearize(FJ, xeq=[0, NAN, 0, 0]),
        ArgumentError,
        "xeq",
    ),
    "linearize xeq length": (
        lambda: zd.linearize(FJ, xeq=[0, 0, 0]),
        DesignError,
        "4 state",
    ),
    "linearize ueq string": (
        lambda: zd.linearize(FJ, ueq="0"),
        ArgumentTypeError,
        "ueq",
    ),
    "linearize system": (lambda: zd.linearize("fj"), DesignError, "AffineSystem"),
    "linearize params": (
        lambda: zd.linearize(FJ, params={"Ks": 1.0}),
        ArgumentError,
        "'Ks'",
    ),
    "op y nan": (lambda: zd.operating_point(FJ, y=NAN), ArgumentError, "y must be"),
    "op y string": (
        lambda: zd.operating_point(FJ, y="0"),
        ArgumentTypeError,
        "y must be",
    ),
    "op u0 None": (lambda: zd.operating_point(FJ, u0=None), ArgumentTypeError, "u0"),
    "op params nan": (
        lambda: zd.operating_point(FJ, params={"K_s": NAN}),
        ArgumentError,
        "K_s",
    ),
    "plant_block outputs": (
        lambda: plant_block(FJ, outputs="state"),
        ArgumentError,
        "unknown outputs",
    ),
    "plant_block system": (lambda: plant_block(ZD), ArgumentTypeError, "AffineSystem"),
    # metrics
    "metrics transient": (
        lambda: zd.tracking_metrics(RESP, t_transient=5.0),
        ArgumentError,
        "after the last sample",
    ),
    "metrics tol nan": (
        lambda: zd.tracking_metrics(RESP, tol=NAN),
        ArgumentError,
        "tol",
    ),
    "metrics missing": (
        lambda: zd.tracking_metrics(RESP, error="err"),
        ArgumentError,
        "no output 'err'",
    ),
    "metrics non-finite": (
        lambda: zd.tracking_metrics(NAN_RESP),
        ArgumentError,
        "non-finite",
    ),
    "metrics response": (
        lambda: zd.tracking_metrics([1, 2]),
        ArgumentTypeError,
        "TimeResponse",
    ),
    "metrics name type": (
        lambda: zd.tracking_metrics(RESP, error=3),
        ArgumentTypeError,
        "error",
    ),
    "metrics transient string": (
        lambda: zd.tracking_metrics(RESP, t_transient="1"),
        ArgumentTypeError,
        "t_transient",
    ),
    "metrics t_final nan": (
        lambda: zd.tracking_metrics(RESP, t_final=NAN),
        ArgumentError,
        "t_final",
    ),
    "convergence tol nan": (
        lambda: zd.convergence_time([0, 1], [1, 0], NAN),
        ArgumentError,
        "tol",
    ),
    "convergence tol zero": (
        lambda: zd.convergence_time([0, 1], [1, 0], 0),
        ArgumentError,
        "tol must be >",
    ),
    "convergence lengths": (
        lambda: zd.convergence_time([0, 1, 2], [1, 0], 0.1),
        ArgumentError,
        "same length",
    ),
    "convergence empty": (
        lambda: zd.convergence_time([], [], 0.1),
        ArgumentError,
        "non-empty",
    ),
    "convergence nan": (
        lambda: zd.convergence_time([0, 1], [1, NAN], 0.1),
        ArgumentError,
        "NaN",
    ),
    "convergence strings": (
        lambda: zd.convergence_time(["a", "b"], [1, 0], 0.1),
        ArgumentTypeError,
        "time",
    ),
}


@pytest.mark.parametrize("call, kind, fragment", CASES.values(), ids=list(CASES))
def test_bad_input(call, kind, fragment):
    assert issubclass(kind, zd.ZDControlError)
    with pytest.raises(kind) as info:
        call()
    assert fragment in str(info.value)


def test_numpy_numbers_are_accepted():
    ctrl = zd.zgd_controller(FJ, np.int64(10), np.float64(1e-5), u0=np.float32(0.5))
    assert ctrl.design.lambdas == (10.0,) * 4 and ctrl.x0 == {"u": 0.5}
    assert zd.zd_design(FJ, np.array([1, 2, 3, 4])).coefficients == (10, 35, 50, 24)
    assert zd.zd_design(FJ, 1, order=np.int64(5)).order == 5
