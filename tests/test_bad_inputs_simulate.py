"""Bad inputs to simulate, simulate_many, compile_loop, initial_state, CompiledLoop.

Each case is ``(call, exception class, message fragment)``; every call that
takes a backend runs on each backend where it applies, which must refuse the
input with the same class and message. The last test fuzzes the numeric
arguments of simulate (hypothesis, derandomized): only zdcontrol errors (or
Python's TypeError for a wrong keyword) may escape.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import zdcontrol as zd
from zdcontrol.sim import cache, jit

BACKENDS = ["control", "python", "numba"]
T = np.linspace(0, 0.2, 5)
NAN, INF = math.nan, math.inf


@pytest.fixture(scope="module")
def loop(fj_linear):
    return zd.closed_loop(
        fj_linear,
        zd.zd_controller(fj_linear, 10),
        zd.reference("sin(t)", 4),
        disturbance=True,
    )


def sim(**kw):
    return lambda loop, backend: zd.simulate(
        loop, **{"timepts": T, **kw}, backend=backend
    )


def many(**kw):
    return lambda loop, backend: zd.simulate_many(
        loop, **{"timepts": T, **kw}, backend=backend, progress=False
    )


A, AT = zd.ArgumentError, zd.ArgumentTypeError

# (name, call(loop, backend), exception class, message fragment)
CASES = [
    # simulate: keywords
    ("misspelled keyword", sim(rtoll=1e-6), TypeError, "rtoll"),
    ("old **kwargs option", sim(max_step=0.1), TypeError, "max_step"),
    ("jit keyword", sim(jit=True), TypeError, "jit"),
    ("X0 and initial_state", sim(X0=[0] * 4, initial_state=[0] * 4), A, "not both"),
    # simulate: tolerances and method
    ("nan rtol", sim(rtol=NAN), A, "rtol must be a finite real number"),
    ("inf rtol", sim(rtol=INF), A, "rtol must be a finite real number"),
    ("negative rtol", sim(rtol=-1e-6), A, "rtol must be >"),
    ("zero atol", sim(atol=0.0), A, "atol must be >"),
    ("nan atol", sim(atol=NAN), A, "atol must be a finite real number"),
    ("string rtol", sim(rtol="1e-6"), AT, "rtol must be a real number"),
    ("complex atol", sim(atol=1e-6 + 1j), AT, "atol must be a real number"),
    ("bool rtol", sim(rtol=True), AT, "rtol must be a real number"),
    ("unknown method", sim(method="lsoda"), A, "unknown method 'lsoda'"),
    ("method not a string", sim(method=3), AT, "method must be a string"),
    ("unknown backend", sim(backend_="x"), TypeError, "backend_"),
    # simulate: solver_kwargs, divergence_bound, on_failure
    ("unknown solver option", sim(solver_kwargs={"max_stp": 1}), A, "max_stp"),
    ("solver_kwargs not a dict", sim(solver_kwargs=[1]), AT, "solver_kwargs must"),
    ("nan max_step", sim(solver_kwargs={"max_step": NAN}), A, "max_step"),
    ("negative first_step", sim(solver_kwargs={"first_step": -1}), A, "first_step"),
    ("nan divergence bound", sim(divergence_bound=NAN), A, "divergence_bound"),
    ("zero divergence bound", sim(divergence_bound=0), A, "divergence_bound must"),
    ("string divergence bound", sim(divergence_bound="1e3"), AT, "divergence_bound"),
    ("unknown on_failure", sim(on_failure="ignore"), A, "unknown on_failure"),
    # simulate: timepts
    ("nan in timepts", sim(timepts=[0, NAN, 1]), A, "timepts has 1 NaN"),
    ("inf in timepts", sim(timepts=[0, 1, INF]), A, "timepts has 1 NaN"),
    ("decreasing timepts", sim(timepts=[0, 2, 1]), A, "strictly increasing"),
    ("repeated timepts", sim(timepts=[0, 1, 1]), A, "strictly increasing"),
    ("one time", sim(timepts=[0.0]), A, "at least 2 times"),
    ("2-D timepts", sim(timepts=[[0, 1], [2, 3]]), A, "1 dimension"),
    ("string timepts", sim(timepts="0:10"), AT, "timepts must be"),
    ("None timepts", sim(timepts=None), AT, "timepts must be"),
    ("complex timepts", sim(timepts=[0, 1j]), AT, "timepts must be an array"),
    # simulate: initial state
    ("unknown state name", sim(X0={"x9": 1.0}), A, "unknown state 'x9'"),
    ("wrong state length", sim(X0=[0, 0, 0]), A, "has shape (3,)"),
    ("nan initial state", sim(X0=[0, NAN, 0, 0]), A, "initial state has 1 NaN"),
    ("nan initial value", sim(X0={"x1": NAN}), A, "initial state of 'x1'"),
    ("inf initial state", sim(X0=[INF, 0, 0, 0]), A, "initial state has 1 NaN"),
    ("complex initial state", sim(X0=[1j, 0, 0, 0]), AT, "initial state must be"),
    ("string initial state", sim(X0="0000"), AT, "got a string"),
    ("string initial value", sim(X0={"x1": "0.1"}), AT, "initial state of 'x1'"),
    # simulate: params
    ("unknown parameter", sim(params={"K_x": 1.0}), A, "unknown parameter 'K_x'"),
    ("nan parameter", sim(params={"K_s": NAN}), A, "params['K_s'] must be a finite"),
    ("string parameter", sim(params={"K_s": "1.6"}), AT, "params['K_s'] must be"),
    ("params not a dict", sim(params=[1.6]), AT, "params must be a dict"),
    ("complex parameter", sim(params={"m": 1j}), AT, "params['m'] must be"),
    # simulate: inputs
    ("unknown input", sim(inputs={"w": 1.0}), A, "unknown input 'w'"),
    ("nan input", sim(inputs={"d": NAN}), A, "inputs['d'] has 1 NaN"),
    ("nan input array", sim(inputs=np.full(5, NAN)), A, "inputs has 5 NaN"),
    ("input of wrong length", sim(inputs={"d": [1, 2]}), A, "inputs['d'] has shape"),
    ("inputs of wrong shape", sim(inputs=np.zeros((2, 3))), A, "do not fit"),
    ("string input", sim(inputs={"d": "1"}), AT, "inputs['d'] must be"),
    ("callable inputs", sim(inputs=np.sin), AT, "callables go in the dict"),
    ("complex input", sim(inputs={"d": 1j}), AT, "inputs['d'] must be"),
    # simulate_many
    ("many: misspelled X0", many(X0=[[0] * 4]), TypeError, "X0"),
    ("many: jit", many(jit=False), TypeError, "jit"),
    ("many: dict of states", many(initial_states={"x1": 1}), AT, "got a dict"),
    ("many: empty states", many(initial_states=[]), A, "initial_states is empty"),
    ("many: empty params", many(params=[]), A, "params is empty"),
    ("many: lengths differ", many(X0s=[None] * 2, params=[{}] * 3), A, "params has 3"),
    ("many: both aliases", many(X0s=[None], initial_states=[None]), A, "not both"),
    ("many: chunksize 0", many(chunksize=0), A, "chunksize must be >= 1"),
    ("many: chunksize -1", many(chunksize=-1), A, "chunksize must be >= 1"),
    ("many: chunksize float", many(chunksize=2.0), AT, "chunksize must be an integer"),
    ("many: executor string", many(executor="2"), AT, "executor must be"),
    ("many: executor 0", many(executor=0), A, "executor must be >= 1"),
    ("many: executor bool", many(executor=True), AT, "executor must be"),
    ("many: nan rtol", many(rtol=NAN), A, "rtol must be a finite real number"),
    ("many: bad state", many(initial_states=[[0] * 3]), A, "has shape (3,)"),
    ("many: bad params", many(params=[{"K_x": 1}]), A, "unknown parameter 'K_x'"),
    ("many: states a string", many(initial_states="x1"), AT, "one entry per run"),
    ("many: on_failure", many(on_failure=False), AT, "on_failure must be"),
]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_refused_on_every_backend(loop, backend, call, error, fragment):
    with pytest.raises(error) as info:
        call(loop, backend)
    if error is not TypeError:
        assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


@pytest.fixture(scope="module")
def compiled(loop):
    return zd.compile_loop(loop, backend="python")


def integrate(**kw):
    def call(c):
        args = {
            "timepts": T,
            "x0": np.zeros(4),
            "p": c.param_vector(),
            "U": np.zeros((1, T.size)),
        }
        return c.integrate(**{**args, **kw})

    return call


COMPILED_CASES = [
    ("short parameter vector", integrate(p=np.zeros(3)), A, "parameter vector has 3"),
    ("long parameter vector", integrate(p=np.zeros(30)), A, "parameter vector has 30"),
    ("nan parameter vector", integrate(p=np.full(9, NAN)), A, "parameter vector has"),
    ("short state", integrate(x0=np.zeros(2)), A, "initial state has 2 entries"),
    ("nan state", integrate(x0=np.full(4, NAN)), A, "initial state has 4 NaN"),
    ("inputs shape", integrate(U=np.zeros((2, 2))), A, "inputs of shape (2, 2)"),
    ("nan rtol", integrate(rtol=NAN), A, "rtol must be a finite real number"),
    ("unknown method", integrate(method="Euler"), A, "unknown method 'Euler'"),
    ("bad timepts", integrate(timepts=[0, 0]), A, "strictly increasing"),
    ("kwargs", integrate(max_step=1.0), TypeError, "max_step"),
    ("param name", lambda c: c.param_vector({"K_x": 1}), A, "unknown name 'K_x'"),
    ("param value", lambda c: c.param_vector({"K_s": NAN}), A, "K_s"),
    ("input shape", lambda c: c.input_array(T, np.zeros(7)), A, "do not fit"),
    ("input nan", lambda c: c.input_array(T, NAN), A, "inputs has 1 NaN"),
    ("simulate kwargs", lambda c: c.simulate(T, np.zeros(4), jit=1), TypeError, "jit"),
    (
        "simulate on_failure",
        lambda c: c.simulate(T, np.zeros(4), on_failure="x"),
        A,
        "unknown on_failure",
    ),
]


@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    [case[1:] for case in COMPILED_CASES],
    ids=[case[0] for case in COMPILED_CASES],
)
def test_compiled_loop_methods(compiled, call, error, fragment):
    with pytest.raises(error) as info:
        call(compiled)
    if error is not TypeError:
        assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


OTHER_CASES = [
    ("compile_loop backend", lambda L: zd.compile_loop(L, backend="gpu"), A, "gpu"),
    ("compile_loop jit", lambda L: zd.compile_loop(L, jit=True), TypeError, "jit"),
    ("initial_state name", lambda L: zd.initial_state(L, {"u": 1}), A, "unknown"),
    ("initial_state key", lambda L: zd.initial_state(L, {1: 0.0}), AT, "strings"),
    ("initial_state nan", lambda L: zd.initial_state(L, [NAN] * 4), A, "NaN"),
    ("simulate backend", lambda L: zd.simulate(L, T, backend="gpu"), A, "gpu"),
    ("backend type", lambda L: zd.simulate(L, T, backend=None), AT, "backend must"),
]


@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    [case[1:] for case in OTHER_CASES],
    ids=[case[0] for case in OTHER_CASES],
)
def test_other_entry_points(loop, call, error, fragment):
    with pytest.raises(error) as info:
        call(loop)
    if error is not TypeError:
        assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)


def test_numba_backend_without_numba(loop, monkeypatch):
    monkeypatch.setattr(jit, "numba_available", lambda: False)
    monkeypatch.setattr(cache, "numba_available", lambda: False)
    monkeypatch.setattr(cache, "_CACHE", type(cache._CACHE)())
    with pytest.raises(zd.ArgumentError, match="needs numba"):
        zd.simulate(loop, T, backend="numba")


numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**6), max_value=10**6),
    st.just("1e-6"),
    st.just(None),
    st.just(True),
    st.complex_numbers(max_magnitude=1e3),
)


@settings(
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    rtol=numbers,
    atol=numbers,
    bound=numbers,
    t_end=numbers,
    x1=numbers,
    d=numbers,
)
def test_fuzzed_numbers_raise_only_library_errors(
    loop, rtol, atol, bound, t_end, x1, d
):
    try:
        resp = zd.simulate(
            loop,
            [0.0, 0.05, t_end] if t_end is not None else None,
            inputs={"d": d},
            X0={"x1": x1},
            backend="python",
            rtol=rtol,
            atol=atol,
            divergence_bound=bound,
            on_failure="return",
        )
    except zd.ZDControlError:
        return
    assert resp.outcome.status in ("ok", "diverged", "singular", "solver failure")
