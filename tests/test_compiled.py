"""The compiled backend: equivalence with python-control, guards, failures.

Expected values come from python-control's own simulation of the same loop
(an independent implementation of the interconnection), from closed forms
derived by hand, and from finite differences.
"""

import pickle
import warnings

import control as ct
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.sim import cache, compiled, jit
from zdcontrol.sim.simulate import BACKENDS

# Both backends integrate the same ODE with rtol=1e-8, atol=1e-10 (the
# simulate defaults); their global errors are a few 1e-8 relative, so the
# trajectories must agree to well within these bounds.
RTOL, ATOL = 1e-5, 1e-6


def both(loop, T, **kw):
    ref = zd.simulate(loop, T, backend="control", **kw)
    new = zd.simulate(loop, T, backend="python", **kw)
    assert new.info.backend == "python"
    assert ref.info.backend == "control"
    assert new.outcome.status == ref.outcome.status == "ok"
    assert new.output_labels == ref.output_labels
    assert new.state_labels == ref.state_labels
    assert new.input_labels == ref.input_labels
    assert new.outputs.shape == ref.outputs.shape
    assert new.inputs.shape == ref.inputs.shape
    np.testing.assert_array_equal(new.time, ref.time)
    np.testing.assert_allclose(new.states, ref.states, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(new.outputs, ref.outputs, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(new.inputs, ref.inputs, rtol=0, atol=1e-12)
    return ref, new


@pytest.fixture(scope="module")
def fig3(fj_linear):
    ctrl = zd.zd_controller(fj_linear, [10, 10, 10, 10])
    return zd.closed_loop(fj_linear, ctrl, zd.reference("pi*sin(t)/4 + pi/4", 4))


def test_backends_tuple():
    assert set(BACKENDS) == {"auto", "python", "numba", "control", "compiled"}


def test_figure3_matches_control_and_closed_form(fig3):
    T = np.linspace(0, 3, 301)
    _, resp = both(fig3, T)
    # From x = 0: e(0) = -pi/4, e'(0) = -pi/4, e''(0) = 0, e'''(0) = pi/4
    # (y'' = -K_s/J_l x3 + m g h/J_l sin(x1 + x3) and y''' vanish at x = 0),
    # and e obeys (d/dt + 10)^4 e = 0, so e = (a0 + a1 t + a2 t^2 + a3 t^3)
    # exp(-10 t).
    t = sp.Symbol("t")
    a = sp.symbols("a0:4")
    e = sum(ai * t**i for i, ai in enumerate(a)) * sp.exp(-10 * t)
    q = sp.pi / 4
    sol = sp.solve(
        [sp.diff(e, t, k).subs(t, 0) - v for k, v in enumerate([-q, -q, 0, q])], a
    )
    closed = sp.lambdify(t, e.subs(sol))(T)
    np.testing.assert_allclose(resp.outputs[2], closed, atol=1e-6)


def test_figure3_numba_matches_control(fig3):
    T = np.linspace(0, 2, 201)
    ref = zd.simulate(fig3, T, backend="control", rtol=1e-9, atol=1e-11)
    new = zd.simulate(fig3, T, backend="numba", rtol=1e-9, atol=1e-11)
    assert new.info.backend == "numba"
    assert zd.compile_loop(fig3, backend="numba").backend == "numba"
    np.testing.assert_allclose(new.outputs, ref.outputs, rtol=1e-6, atol=1e-7)


def test_figure5_loop(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    loop = zd.closed_loop(fj_linear, ctrl, zd.reference("sin(t)*exp(-t/20)", 4))
    both(loop, np.linspace(0, 3, 151), X0={"x1": 0.2})


def test_zgd_loop(fj_nonlinear):
    ctrl = zd.zgd_controller(fj_nonlinear, [5, 5], eta=1e3)
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    both(loop, np.linspace(0, 1, 101), X0={"x1": 0.5})


def test_stiff_zgd_radau_and_bdf_agree_with_lsoda(fj_nonlinear):
    ctrl = zd.zgd_controller(fj_nonlinear, [5, 5], eta=1e6)
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    T = np.linspace(0, 2, 101)
    base = zd.simulate(loop, T, X0={"x1": 0.5}, rtol=1e-9, atol=1e-11)
    for method in ("Radau", "BDF"):
        other = zd.simulate(loop, T, X0={"x1": 0.5}, method=method)
        np.testing.assert_allclose(other.outputs, base.outputs, rtol=1e-4, atol=1e-5)


def test_disturbance_input(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    loop = zd.closed_loop(fj_linear, ctrl, zd.reference("sin(t)", 4), disturbance=True)
    T = np.linspace(0, 1, 101)
    ref, _ = both(loop, T, inputs={"d": lambda t: 0.5 * np.sin(3 * t)})
    np.testing.assert_allclose(ref.inputs[0], 0.5 * np.sin(3 * T))


def test_plant_parameters_override_by_name(fig3):
    T = np.linspace(0, 1, 101)
    both(fig3, T, params={"K_s": 1.8, "m": 0.5})
    with pytest.raises(zd.ArgumentError, match="K_x"):
        zd.simulate(fig3, T, params={"K_x": 1.0})


def test_hand_wired_interconnect_equals_closed_loop(fj_linear):
    plant = fj_linear.to_iosys()
    ctrl = zd.zd_controller(fj_linear, 10)
    ref = zd.reference("pi*sin(t)/4 + pi/4", 4)
    conns = [[f"zd.{s}", f"plant.{s}"] for s in ("x1", "x2", "x3", "x4")]
    conns += [[f"zd.yd[{k}]", f"ref.yd[{k}]"] for k in range(5)]
    conns += [["plant.u", "zd.u"]]
    loop = ct.interconnect(
        [plant, ref, ctrl],
        connections=conns,
        outlist=["plant.y", "zd.u"],
        outputs=["y", "u"],
        name="hand",
    )
    T = np.linspace(0, 1, 101)
    _, hand = both(loop, T)
    std = zd.closed_loop(fj_linear, ctrl, ref)
    np.testing.assert_allclose(
        hand.outputs[0], zd.simulate(std, T).outputs[0], rtol=1e-12, atol=1e-12
    )


def test_linear_blocks_summing_junction_and_pi(fj_linear):
    plant = fj_linear.to_iosys()
    ref = zd.reference("0.2*sin(t)", 0)
    err = ct.summing_junction(["r", "-y"], "e", name="err")
    pi = ct.ss(ct.tf([2.0, 3.0], [1, 0]), inputs="e", outputs="u", name="pi")
    loop = ct.interconnect(
        [plant, ref, err, pi],
        connections=[
            ["err.r", "ref.yd[0]"],
            ["err.y", "plant.y"],
            ["pi.e", "err.e"],
            ["plant.u", "pi.u"],
        ],
        outlist=["plant.y", "pi.u"],
        outputs=["y", "u"],
        name="pi-loop",
        check_unused=False,
    )
    both(loop, np.linspace(0, 2, 201))


def test_pure_linear_loop_closed_form():
    # x'' = -4 x + r: with r = 0, x(t) = cos(2 t) from x(0) = 1, x'(0) = 0;
    # with r = 4 and x(0) = 0, x(t) = 1 - cos(2 t). (A SISO response is
    # squeezed to 1-D, as python-control does.)
    plant = ct.ss(
        [[0, 1], [0, 0]],
        [[0], [1]],
        [[1, 0]],
        [[0]],
        name="di",
        inputs="u",
        outputs="y",
    )
    gain = ct.ss(
        np.zeros((0, 0)),
        np.zeros((0, 1)),
        np.zeros((1, 0)),
        [[-4.0]],
        inputs="y",
        outputs="u",
        name="k",
    )
    loop = ct.interconnect(
        [plant, gain],
        connections=[["k.y", "di.y"], ["di.u", "k.u"]],
        inplist=["di.u"],
        inputs=["r"],
        outlist=["di.y"],
        outputs=["y"],
    )
    T = np.linspace(0, 3, 61)
    free = zd.simulate(loop, T, X0=[1.0, 0.0], backend="compiled")
    np.testing.assert_allclose(free.outputs, np.cos(2 * T), atol=1e-7)
    forced = zd.simulate(loop, T, inputs=4.0, backend="compiled")
    np.testing.assert_allclose(forced.outputs, 1 - np.cos(2 * T), atol=1e-7)


def test_pid_and_lqr_loops(fj_linear):
    from zdcontrol.blocks import baselines as linear

    T = np.linspace(0, 1, 101)
    pid = linear.pid_controller(fj_linear)
    both(zd.closed_loop(fj_linear, pid, zd.reference("0.2*sin(t)", 0)), T)
    lqr = linear.lqr_tracker(fj_linear)
    both(zd.closed_loop(fj_linear, lqr, zd.reference("0.2*sin(t)", 4)), T)


def test_opaque_block_falls_back_with_a_warning(fj_linear):
    # A saturation that never saturates: the answer must equal the loop
    # without the actuator.
    sat = ct.nlsys(
        None,
        lambda t, x, u, p: np.clip(u, -1e3, 1e3),
        inputs=["v"],
        outputs=["w"],
        name="sat",
    )
    ctrl = zd.zd_controller(fj_linear, 10)
    ref = zd.reference("0.2*sin(t)", 4)
    loop = zd.closed_loop(fj_linear, ctrl, ref, actuator=sat)
    T = np.linspace(0, 1, 51)
    with pytest.warns(zd.FallbackWarning, match="'sat'"):
        resp = zd.simulate(loop, T)
    assert resp.info.backend == "control"
    plain = zd.simulate(zd.closed_loop(fj_linear, ctrl, ref), T)
    np.testing.assert_allclose(resp.outputs, plain.outputs, rtol=RTOL, atol=ATOL)
    with pytest.raises(zd.ModelError, match="sat"):
        zd.compile_loop(loop)


def test_algebraic_loop_is_a_model_error():
    v = sp.Symbol("v")

    def gain(name):
        return zd.SymbolicIOSystem(
            states=[],
            inputs=[v],
            dynamics=[],
            outputs=[v / 2],
            name=name,
            input_names=["u"],
            output_names=["y"],
        )

    a, b = gain("a"), gain("b")
    loop = ct.interconnect(
        [a, b],
        connections=[["a.u", "b.y"], ["b.u", "a.y"]],
        outlist=["a.y"],
        outputs=["y"],
        name="alg",
    )
    with pytest.raises(zd.ModelError, match="algebraic loop"):
        zd.compile_loop(loop)


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_singularity_at_start(fj_nonlinear, backend):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(fj_nonlinear, [5, 5])
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    compiled = zd.compile_loop(loop, backend=backend)
    x0 = zd.initial_state(loop, {"x1": 0.3, "x3": 0.3})
    with pytest.raises(zd.SingularityError) as info:
        compiled.simulate(np.linspace(0, 1, 11), x0)
    # a(x) = 2 K_m K_g (x1 - x3)/(R_m J_h) = 0 exactly at x1 = x3
    assert info.value.t == 0.0
    np.testing.assert_array_equal(info.value.x, [0.3, 0, 0.3, 0])
    assert info.value.value == 0.0


def test_singularity_during_run_matches_control(fj_nonlinear):
    # Tracking y2 = x1^2 + x3^2 -> 0.02 drives x1 - x3 (the divisor) toward
    # zero; the law exceeds umax = 1e6 before |a| reaches tol.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(fj_nonlinear, [5, 5])
    loop = zd.closed_loop(fj_nonlinear, ctrl, zd.reference("0.02 + 0.3*exp(-t)", 2))
    T = np.linspace(0, 3, 31)
    errors = []
    for backend in ("control", "python"):
        with pytest.raises(zd.SingularityError) as info:
            zd.simulate(loop, T, X0={"x1": 0.5, "x3": 0.1}, backend=backend)
        errors.append(info.value)
    ref, new = errors
    assert 0 < ref.t < 3
    assert new.t == pytest.approx(ref.t, abs=1e-4)
    np.testing.assert_allclose(new.x, ref.x, rtol=0.05)
    assert str(new).split(" = ")[0] == str(ref).split(" = ")[0]
    # both name the command limit that stopped the run, not the divisor
    for error in errors:
        assert "exceeds the limit umax = " in str(error)
        assert "fell below" not in str(error).split(";")[0]


@pytest.mark.parametrize("method", ["LSODA", "RK45"])
def test_finite_time_blow_up_is_a_simulation_error(method):
    # x' = x^2 from x(0) = 1: x = 1/(1 - t) blows up at t = 1.
    blk = zd.AffineSystem(["x"], ["x**2"], [1], "x").to_iosys(name="p")
    k = ct.ss([], [], [], [[0.0]], inputs="y", outputs="u", name="k")
    loop = ct.interconnect(
        [blk, k],
        connections=[["k.y", "p.y"], ["p.u", "k.u"]],
        outlist=["p.y"],
        outputs=["y"],
        name="blow",
        check_unused=False,
    )
    with pytest.raises(zd.DivergenceError, match="grew without bound") as info:
        zd.simulate(loop, np.linspace(0, 2, 21), X0=[1.0], method=method)
    assert info.value.t == pytest.approx(1.0, abs=0.06)
    assert "method=" not in str(info.value)


def test_jacobian_matches_finite_differences(fig3, rng):
    loop = zd.compile_loop(fig3, backend="python")
    fn = loop.functions()
    p = loop.param_vector()
    T, U = np.array([0.0, 1.0]), np.zeros((0, 2))
    n = loop.nstates
    x = rng.uniform(-0.5, 0.5, n)
    J = np.empty((n, n))
    assert fn["jac"](0.7, x, p, T, U, J) == 0
    h = 1e-6

    def rhs(z):
        out = np.empty(n)
        assert fn["rhs"](0.7, z, p, T, U, out) == 0
        return out

    for j in range(n):
        dx = np.zeros(n)
        dx[j] = h
        fd = rhs(x + dx) - rhs(x - dx)
        np.testing.assert_allclose(J[:, j], fd / (2 * h), rtol=1e-5, atol=1e-4)


def test_without_numba_uses_python_code(fig3, monkeypatch):
    monkeypatch.setattr(jit, "numba_available", lambda: False)
    loop = compiled.CompiledLoop(fig3)
    assert loop.backend == "python"
    with pytest.raises(zd.ArgumentError, match="needs numba"):
        compiled.CompiledLoop(fig3, backend="numba")
    T = np.linspace(0, 1, 11)
    resp = loop.simulate(T, np.zeros(4))
    # the same numbers as numba's, to the last bit
    np.testing.assert_array_equal(resp.outputs, zd.simulate(fig3, T).outputs)


def test_cache_pickle_and_timings(fig3):
    T = np.linspace(0, 1, 11)
    cache._CACHE.clear()
    first = zd.simulate(fig3, T, backend="python")
    second = zd.simulate(fig3, T, backend="python")
    assert first.info.compile_time > 0 and second.info.compile_time == 0.0
    assert second.info.integration_time > 0
    loop = zd.compile_loop(fig3, backend="python")
    assert loop is zd.compile_loop(fig3, backend="python")
    assert loop.compile_time == loop.fuse_time + loop.build_time
    clone = pickle.loads(pickle.dumps(loop))
    np.testing.assert_array_equal(
        clone.simulate(T, np.zeros(4)).outputs, second.outputs
    )


def test_bad_inputs_shape(fj_linear):
    ctrl = zd.zd_controller(fj_linear, 10)
    loop = zd.closed_loop(fj_linear, ctrl, zd.reference("sin(t)", 4), disturbance=True)
    with pytest.raises(zd.ArgumentError, match="do not fit"):
        zd.simulate(loop, np.linspace(0, 1, 11), inputs=np.zeros((2, 3)))
