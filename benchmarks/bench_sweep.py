"""Figure 4 sweep: 1000 initial states of the ZD loop with simulate_many.

ZD controller (lambda = 10 x 4) on the linear output, reference
pi sin(t)/4 + pi/4, 10 s sampled every 10 ms, LSODA rtol 1e-8 atol 1e-10
(the simulate defaults); initial states uniform in [-1, 1]^4 (seed 4).
Reports simulations per second: serial and over a process pool with
simulate_many, against looping python-control over a sample of the states.

Run: ``python benchmarks/bench_sweep.py [--cold] [--runs N] [--workers W]``
"""

import argparse
import time

import numpy as np
from _timing import cold_cache_if_requested

cold = cold_cache_if_requested()

import zdcontrol as zd  # noqa: E402

T = np.linspace(0, 10, 1001)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cold", action="store_true")
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--control-sample", type=int, default=10)
    args = parser.parse_args()

    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )
    rng = np.random.default_rng(4)
    X0s = rng.uniform(-1, 1, (args.runs, 4))

    start = time.perf_counter()
    compiled = zd.compile_loop(loop, backend="numba")
    compile_s = time.perf_counter() - start

    start = time.perf_counter()
    serial = zd.simulate_many(loop, T, X0s=X0s, progress=False, backend="numba")
    serial_s = time.perf_counter() - start

    start = time.perf_counter()
    pooled = zd.simulate_many(
        loop, T, X0s=X0s, executor=args.workers, progress=False, backend="numba"
    )
    pooled_s = time.perf_counter() - start
    same = all(
        np.array_equal(a.states, b.states) for a, b in zip(serial, pooled, strict=True)
    )

    n = args.control_sample
    start = time.perf_counter()
    control = [zd.simulate(loop, T, X0=x0, backend="control") for x0 in X0s[:n]]
    control_s = time.perf_counter() - start
    diff = max(
        np.max(np.abs(c.states - s.states))
        for c, s in zip(control, serial[:n], strict=True)
    )
    final = np.array([np.abs(r.outputs[2, -1]) for r in serial])

    print(f"Figure 4 sweep: {args.runs} initial states, 10 s, {T.size} samples")
    print(f"numba cache: {'cold (empty)' if cold else 'as found on disk'}")
    print(f"compile_loop: {compile_s:.3f} s (backend={compiled.backend})")
    print(
        f"simulate_many serial:           {serial_s:7.2f} s  "
        f"{args.runs / serial_s:8.1f} sims/s"
    )
    print(
        f"simulate_many {args.workers} processes:      {pooled_s:7.2f} s  "
        f"{args.runs / pooled_s:8.1f} sims/s  (identical to serial: {same})"
    )
    print(
        f"ct.input_output_response loop:  {control_s:7.2f} s  "
        f"{n / control_s:8.2f} sims/s  (over {n} of the states)"
    )
    print(
        f"speed-up serial / control:      {control_s / n * args.runs / serial_s:8.0f} x"
    )
    print(
        f"speed-up pooled / control:      {control_s / n * args.runs / pooled_s:8.0f} x"
    )
    print(f"max |x_compiled - x_control| over the sample: {diff:.2e}")
    print(f"max |e(10 s)| over all runs: {final.max():.2e}")


if __name__ == "__main__":
    main()
