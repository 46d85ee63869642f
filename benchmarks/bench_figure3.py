"""Figure 3 loop: python-control vs compiled backend vs a hand-written floor.

ZD controller (lambda = 10 x 4) on the flexible joint with the linear output,
reference pi sin(t)/4 + pi/4, 20 s sampled every 10 ms, x(0) = 0, LSODA with
rtol 1e-9 and atol 1e-11 everywhere.

Run: ``python benchmarks/bench_figure3.py [--cold]`` (``--cold``: empty
compilation cache, to measure the first-ever compilation).
"""

import time

import numpy as np
from _timing import best_of, cold_cache_if_requested, row

cold = cold_cache_if_requested()

import _reference as ref  # noqa: E402
from scipy.integrate import odeint  # noqa: E402

import zdcontrol as zd  # noqa: E402

RTOL, ATOL = 1e-9, 1e-11
T = np.linspace(0, 20, 2001)


def main():
    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )
    kw = {"method": "LSODA", "rtol": RTOL, "atol": ATOL}

    # the plain-Python tier first, so that it pays the (cold) sympy work
    start = time.perf_counter()
    auto_first = zd.simulate(loop, T, backend="python", **kw)
    auto_call = time.perf_counter() - start
    start = time.perf_counter()
    first = zd.simulate(loop, T, backend="numba", **kw)
    first_call = time.perf_counter() - start
    compiled = zd.compile_loop(loop, backend="numba")
    comp, c_best, c_med = best_of(
        lambda: zd.simulate(loop, T, backend="numba", **kw), 30
    )
    auto, a_best, a_med = best_of(
        lambda: zd.simulate(loop, T, backend="python", **kw), 5
    )
    ctrl, k_best, k_med = best_of(
        lambda: zd.simulate(loop, T, backend="control", **kw), 3
    )
    c = (40.0, 600.0, 4000.0, 10000.0)
    odeint(ref.zd_linear_rhs, np.zeros(4), T, args=c, rtol=RTOL, atol=ATOL)  # JIT
    hand, h_best, h_med = best_of(
        lambda: odeint(ref.zd_linear_rhs, np.zeros(4), T, args=c, rtol=RTOL, atol=ATOL),
        30,
    )
    hand = hand.T

    print(f"Figure 3 loop, 20 s, {T.size} samples, LSODA rtol={RTOL:g} atol={ATOL:g}")
    print(f"numba cache: {'cold (empty)' if cold else 'as found on disk'}")
    print(
        f"numba backend, first call: {first_call:.3f} s "
        f"(fuse {compiled.fuse_time:.3f} s + build/JIT {compiled.build_time:.3f} s, "
        f"reported compile_time {first.info.compile_time:.3f} s, "
        f"integration {first.info.integration_time * 1e3:.2f} ms)"
    )
    auto_loop = zd.compile_loop(loop, backend="python")
    print(
        f"python backend, first call: {auto_call:.3f} s (fuse {auto_loop.fuse_time:.3f}"
        f" s + build {auto_loop.build_time:.3f} s, reported compile_time "
        f"{auto_first.info.compile_time:.3f} s)"
    )
    print(row("control backend (ct.input_output_response)", k_best, k_med))
    print(row("python backend (generated Python + odeint)", a_best, a_med))
    print(row("numba backend (numba + odeint, cached)", c_best, c_med))
    print(row("hand-written fused numba RHS + odeint", h_best, h_med))
    print(f"speed-up control / numba:         {k_best / c_best:8.1f} x")
    print(f"speed-up control / python:        {k_best / a_best:8.1f} x")
    print(f"numba / hand-written:             {c_best / h_best:8.2f} x")
    for label, a, b in (
        ("x_compiled - x_hand", comp.states, hand),
        ("x_compiled - x_control", comp.states, ctrl.states),
        ("x_auto - x_compiled", auto.states, comp.states),
        ("x_control - x_hand", ctrl.states, hand),
    ):
        print(f"max |{label}|:{' ' * (28 - len(label))}{np.max(np.abs(a - b)):.2e}")


if __name__ == "__main__":
    main()
