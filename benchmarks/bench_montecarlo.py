"""Monte Carlo of the Figure 4 loop under ±20 % parameter uncertainty.

ZD controller (lambda = 10 x 4, designed with the nominal Table 1 values) on
the linear output, reference pi sin(t)/4 + pi/4, x(0) = 0, 10 s sampled
every 10 ms, rtol 1e-8 atol 1e-10, divergence bound 1e3; the plant's eight
Table 1 parameters other than g uniform within ±20 % of nominal (seed 0).
``zd.monte_carlo`` on two numba threads; every configuration runs in its own
process, which reports its wall time, runs/s, the peak of Python/numpy
allocations (tracemalloc) and its peak resident set size (ru_maxrss: it
includes numba and LLVM, about 200-300 MB of baseline).

Run: ``python benchmarks/bench_montecarlo.py [--runs 100000]
[--compare 10000] [--chunks 500 2000 8000]``: the ``--runs`` study with the
default chunk size, then ``--compare`` runs at each chunk size, and the
``--compare`` runs at 4 x ``--compare`` runs with one chunk size.
"""

import argparse
import json
import resource
import subprocess
import sys
import time
import tracemalloc

import numpy as np

import zdcontrol as zd

T = np.linspace(0, 10, 1001)
NAMES = ["K_s", "J_h", "J_l", "K_m", "K_g", "R_m", "m", "h"]


def child(runs: int, chunk: int) -> dict:
    plant = zd.plants.flexible_joint()
    loop = zd.closed_loop(
        plant, zd.zd_controller(plant, [10] * 4), zd.reference("pi*sin(t)/4 + pi/4", 4)
    )
    params = zd.uncertain_params(loop, runs, spread=0.2, names=NAMES, seed=0)
    zd.monte_carlo(loop, T, params=params.iloc[:2], threads=2)  # compile / load
    tracemalloc.start()
    start = time.perf_counter()
    df = zd.monte_carlo(
        loop, T, params=params, chunksize=chunk, threads=2, divergence_bound=1e3
    )
    elapsed = time.perf_counter() - start
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    counts = df["status"].value_counts().to_dict()
    return {
        "runs": runs,
        "chunk": chunk,
        "seconds": elapsed,
        "runs_per_s": runs / elapsed,
        "tracemalloc_peak_MB": peak / 2**20,
        "maxrss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "statuses": counts,
        "max_error_median": float(df["max_error"].median()),
        "max_error_p99": float(df["max_error"].quantile(0.99)),
        "lsoda_runs": int((df["method"] == "LSODA").sum()),
    }


def spawn(runs: int, chunk: int) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--child", str(runs), str(chunk)],
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def show(r: dict):
    print(
        f"{r['runs']:>7d} runs  chunk {r['chunk']:>5d}  {r['seconds']:8.1f} s  "
        f"{r['runs_per_s']:7.0f} runs/s  tracemalloc peak "
        f"{r['tracemalloc_peak_MB']:7.1f} MB  maxrss {r['maxrss_MB']:6.0f} MB  "
        f"{r['statuses']}"
    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--child", nargs=2, type=int)
    parser.add_argument("--runs", type=int, default=100_000)
    parser.add_argument("--compare", type=int, default=10_000)
    parser.add_argument("--chunks", type=int, nargs="+", default=[500, 2000, 8000])
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(*args.child)))
        return
    print("Figure 4 loop, ±20 % on", NAMES, "; 2 numba threads")
    big = spawn(args.runs, 1000)
    show(big)
    print(
        f"  max |e| after 5 s: median {big['max_error_median']:.3g}, 99th "
        f"percentile {big['max_error_p99']:.3g}; LSODA runs {big['lsoda_runs']}"
    )
    print("chunk size against peak memory:")
    for chunk in args.chunks:
        show(spawn(args.compare, chunk))
    show(spawn(4 * args.compare, args.chunks[0]))


if __name__ == "__main__":
    main()
