"""Figure 4 sweep through the batch engine, side by side with CasADi.

ZD controller (lambda = 10 x 4) on the linear output, reference
pi sin(t)/4 + pi/4, 10 s sampled every 10 ms, rtol 1e-8 atol 1e-10; 1000
initial states uniform in [-1, 1]^4 (seed 4), as ``bench_sweep.py``. Runs
per second, in one process, one after the other:

- the batch engine (``zdcontrol.sim.engine.run_batch``, the numba kernels,
  chunks of runs on 1 and 2 threads), states and every output sampled, with
  its default integrator (variable-order Adams, ``method="auto"``) and with
  Dormand–Prince 5(4) (``method="dopri5"``);
- ``simulate_many`` with ``method="LSODA"``, serial (per-run LSODA through
  odeint);
- CasADi's ``integrator("cvodes", ...).map`` over the same initial states,
  serial and with 2 threads, same tolerances and output grid; its right-hand
  side is the hand-typed Figure-4 loop of ``_reference.py`` in CasADi SX
  (CVODES gets its exact Jacobian from CasADi).

Each row is timed ``--repeats`` times (min and median); the compilation is
done before the timing (numba's disk cache). Requires ``pip install
zdcontrol[bench]`` (casadi).

Run: ``python benchmarks/bench_batch.py [--runs 1000] [--repeats 3]``
"""

import argparse
import math
import statistics
import time

import numpy as np
from _reference import AL, BE, B, C, K

import zdcontrol as zd
from zdcontrol.sim.engine import run_batch

T = np.linspace(0, 10, 1001)
RTOL, ATOL = 1e-8, 1e-10


def casadi_map(X0, threads):
    """CVODES over every initial state with ``integrator.map``; (4, runs, N)."""
    import casadi as ca

    x = ca.SX.sym("x", 4)
    t = ca.SX.sym("t")
    x1, x2, x3, x4 = x[0], x[1], x[2], x[3]
    c1, c2, c3, c4 = 40.0, 600.0, 4000.0, 10000.0  # (s + 10)^4
    q = math.pi / 4
    s, co = ca.sin(t), ca.cos(t)
    yd0, yd1, yd2, yd3, yd4 = q * s + q, q * co, -q * s, -q * co, q * s
    y = x1 + x3
    y1 = x2 + x4
    y2 = -B * x3 + C * ca.sin(y)
    y3 = -B * x4 + C * ca.cos(y) * y1
    F = (
        -B * (-(K + B) * x3 + AL * x2 + C * ca.sin(y))
        - C * ca.sin(y) * y1 * y1
        + C * ca.cos(y) * y2
    )
    v = yd4 - c1 * (y3 - yd3) - c2 * (y2 - yd2) - c3 * (y1 - yd1) - c4 * (y - yd0)
    u = (v - F) / (B * BE)
    ode = ca.vertcat(
        x2,
        K * x3 - AL * x2 + BE * u,
        x4,
        -K * x3 + AL * x2 - BE * u - B * x3 + C * ca.sin(x1 + x3),
    )
    dae = {"x": x, "t": t, "ode": ode}
    F_int = ca.integrator(
        "fig4", "cvodes", dae, T[0], T[1:], {"reltol": RTOL, "abstol": ATOL}
    )
    n = X0.shape[0]
    mapped = F_int.map(n, "thread", threads) if threads > 1 else F_int.map(n)

    def run():
        xf = np.asarray(mapped(x0=X0.T)["xf"])  # (4, n * (N - 1))
        out = np.empty((4, n, T.size))
        out[:, :, 0] = X0.T
        out[:, :, 1:] = xf.reshape(4, n, T.size - 1)
        return out

    return run


def timed(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return result, min(times), statistics.median(times)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    n, rep = args.runs, args.repeats

    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )
    X0 = np.random.default_rng(4).uniform(-1, 1, (n, 4))
    start = time.perf_counter()
    kw = {"backend": "numba", "rtol": RTOL, "atol": ATOL}
    run_batch(loop, T, X0[:2], **kw)  # compile (or load numba's cache)
    print(f"Figure 4 sweep: {n} initial states, 10 s, {T.size} samples, rtol {RTOL}")
    print(f"kernel build + first call: {time.perf_counter() - start:.2f} s")

    rows = []
    engine = {}
    chunk = max(1, n // 8)
    for method in ("adams", "dopri5"):
        run_batch(loop, T, X0[:2], method=method, **kw)  # compile / load
        for threads in (1, 2):
            res, best, med = timed(
                lambda m=method, th=threads: run_batch(
                    loop, T, X0, threads=th, chunksize=chunk, method=m, **kw
                ),
                rep,
            )
            engine[method, threads] = res
            rows.append((f"engine ({method}) {threads} thread(s)", best, med))
    many, best, med = timed(
        lambda: zd.simulate_many(loop, T, X0s=X0, method="LSODA", progress=False, **kw),
        rep,
    )
    rows.append(("simulate_many serial (LSODA per run)", best, med))
    casadi = {}
    for threads in (1, 2):
        run = casadi_map(X0, threads)
        casadi[threads], best, med = timed(run, rep)
        label = "serial" if threads == 1 else f"{threads} threads"
        rows.append((f"CasADi cvodes integrator.map, {label}", best, med))

    print(f"{'how':<46s} {'min s':>8s} {'median s':>9s} {'runs/s (best)':>14s}")
    for label, best, med in rows:
        print(f"{label:<46s} {best:8.3f} {med:9.3f} {n / best:14.0f}")
    best = {label: b for label, b, _ in rows}
    cas = min(
        best["CasADi cvodes integrator.map, serial"],
        best["CasADi cvodes integrator.map, 2 threads"],
    )
    for method in ("adams", "dopri5"):
        one, two = (
            best[f"engine ({method}) 1 thread(s)"],
            best[f"engine ({method}) 2 thread(s)"],
        )
        print(
            f"{method}: 2 threads / CasADi map (best of its two rows) "
            f"{cas / two:.2f} x; 1 thread {cas / one:.2f} x; 2 threads / 1 thread "
            f"{one / two:.2f} x; steps/run {engine[method, 2].steps.mean():.0f}"
        )
    states = engine["adams", 2].states
    same = all(
        np.array_equal(engine[m, 1].states, engine[m, 2].states)
        for m in ("adams", "dopri5")
    )
    print(f"engine 1 vs 2 threads bit-identical: {same}")
    d_many = max(np.max(np.abs(r.states - states[i])) for i, r in enumerate(many))
    d_cas = np.max(np.abs(np.moveaxis(casadi[1], 1, 0) - states))
    d_rk = np.max(np.abs(engine["dopri5", 2].states - states))
    print(f"max |x_adams - x_simulate_many| = {d_many:.2e}")
    print(f"max |x_adams - x_casadi| = {d_cas:.2e}")
    print(f"max |x_adams - x_dopri5| = {d_rk:.2e}")
    print(f"statuses: {sorted(set(engine['adams', 2].status))}")


if __name__ == "__main__":
    main()
