"""Stiff ZGD loop (eta = 1e6): implicit solvers with the analytic Jacobian.

ZGD controller (lambda = 10, 10, eta = 1e6, u(0) = 0) on the flexible joint
with the nonlinear output y = x1^2 + x3^2, reference 0.3 + 0.1 sin(t)
(positive, hence reachable), x1(0) = 0.5, 20 s sampled every 10 ms,
rtol 1e-9, atol 1e-11.

Run: ``python benchmarks/bench_stiff_zgd.py [--cold] [--no-control]``
(``--no-control`` skips the slow python-control runs, ~20 s).
"""

import sys
import time

import numpy as np
from _timing import best_of, cold_cache_if_requested, row

cold = cold_cache_if_requested()

import _reference as ref  # noqa: E402
from scipy.integrate import odeint  # noqa: E402

import zdcontrol as zd  # noqa: E402

RTOL, ATOL = 1e-9, 1e-11
T = np.linspace(0, 20, 2001)
ETA = 1e6


def main():
    plant = zd.plants.flexible_joint(output="nonlinear")
    ctrl = zd.zgd_controller(plant, [10, 10], eta=ETA)
    loop = zd.closed_loop(plant, ctrl, zd.reference("0.3 + 0.1*sin(t)", 2))
    x0 = {"x1": 0.5}
    kw = {"X0": x0, "rtol": RTOL, "atol": ATOL}

    start = time.perf_counter()
    first = zd.simulate(loop, T, backend="numba", method="Radau", **kw)
    first_call = time.perf_counter() - start
    print(f"ZGD loop, eta={ETA:g}, 20 s, {T.size} samples, rtol={RTOL:g} atol={ATOL:g}")
    print(f"numba cache: {'cold (empty)' if cold else 'as found on disk'}")
    print(
        f"compiled backend, first call: {first_call:.3f} s (compile_time "
        f"{first.info.compile_time:.3f} s, integration "
        f"{first.info.integration_time:.3f} s)"
    )
    results = {}
    for method in ("Radau", "BDF", "LSODA"):
        resp, best, med = best_of(
            lambda m=method: zd.simulate(loop, T, backend="numba", method=m, **kw),
            5,
        )
        results[method] = resp
        print(row(f"compiled backend, {method} (+ analytic Jacobian)", best, med))
    loose = {"X0": x0, "rtol": 1e-6, "atol": 1e-9}
    for method in ("Radau", "BDF"):
        resp, best, med = best_of(
            lambda m=method: zd.simulate(loop, T, backend="numba", method=m, **loose),
            3,
        )
        diff = np.max(np.abs(resp.states[:4] - results["LSODA"].states[:4]))
        print(row(f"compiled backend, {method}, rtol 1e-6 atol 1e-9", best, med))
        print(f"   max |x - x_LSODA(rtol 1e-9)| (plant states): {diff:.2e}")
    z0 = np.array([0.5, 0, 0, 0, 0.0])
    args = (ETA, 20.0, 100.0)
    odeint(ref.zgd_nonlinear_rhs, z0, T, args=args, rtol=RTOL, atol=ATOL)  # JIT
    hand, h_best, h_med = best_of(
        lambda: odeint(
            ref.zgd_nonlinear_rhs, z0, T, args=args, rtol=RTOL, atol=ATOL, mxstep=10**5
        ),
        5,
    )
    print(row("hand-written numba RHS + odeint (LSODA, FD Jacobian)", h_best, h_med))
    base = results["LSODA"].states
    for method in ("Radau", "BDF"):
        diff = np.max(np.abs(results[method].states[:4] - base[:4]))
        print(f"max |x_{method} - x_LSODA| (plant states): {diff:.2e}")
    dx, du = np.abs(base[:4] - hand.T[:4]), np.abs(base[4] - hand.T[4])
    print(f"max |x_LSODA - x_hand| (plant states):  {np.max(dx):.2e}")
    print(f"max |u_LSODA - u_hand|:                 {np.max(du):.2e}")
    e = results["Radau"].outputs[2]
    print(f"tracking error |e| on the last 10 s: max {np.max(np.abs(e[T >= 10])):.2e}")
    if "--no-control" in sys.argv:
        return
    for method in ("LSODA", "Radau"):
        resp, best, _ = best_of(
            lambda m=method: zd.simulate(loop, T, backend="control", method=m, **kw), 1
        )
        diff = np.max(np.abs(resp.states[:4] - results[method].states[:4]))
        print(row(f"control backend, {method}", best, best))
        print(
            f"   speed-up vs compiled {method}: "
            f"{best / results[method].info.integration_time:.0f} x; "
            f"max |x_control - x_compiled| (plant states): {diff:.2e}"
        )


if __name__ == "__main__":
    main()
