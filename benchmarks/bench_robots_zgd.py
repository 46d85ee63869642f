"""Task-space ZGD on the Panda: its cost against task-space ZD in the same process.

The Panda study's task-space ``path`` scenario (``zd.panda_study("task")``:
the hand's tool centre point on a horizontal circle of 0.05 m at 1 rad/s,
from rest at ``PANDA_HOME``, 2 s, rtol 1e-8, atol 1e-10, python-control's
integrator: the blocks are numeric), run with ``zd.zd_controller(arm, 10)``
(the baseline) and ``zd.zgd_controller(arm, 10, eta)`` for several ``eta``
and integration methods. Each row: the best CPU (process) time over the
repeats, its ratio to the ZD baseline's, the loop evaluations (calls of
python-control's ``_compute_static_io``: one per right-hand side and per
output sample), the controller's law evaluations per loop evaluation, and
the largest hand error (m). ``eta sigma^2`` states the ZGD command's rates at
the start pose (``sigma`` the singular values of ``A = J M^-1``): the
largest is the stiffness the integrator meets, the smallest how fast ``u``
follows the ZD law.

    python benchmarks/bench_robots_zgd.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
import warnings

import numpy as np

import zdcontrol as zd
from zdcontrol.analysis.robot_study import PANDA_HOME, panda_model, panda_scenarios

T = np.linspace(0.0, 2.0, 101)


def loop_of(arm, ctrl):
    """The study's path loop and its initial state."""
    path = panda_scenarios(arm, t_final=2.0)[1].path
    loop = zd.closed_loop(arm, ctrl, zd.reference(list(path), 2))
    x0 = arm.state(PANDA_HOME)
    return loop, np.concatenate([x0, np.zeros(loop.nstates - x0.size)])


def run(loop, x0, method):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        return zd.simulate(loop, T, initial_state=x0, method=method)


def counts(loop, x0, method) -> tuple[int, float]:
    """``(loop evaluations, law evaluations per loop evaluation)``."""
    profile = cProfile.Profile()
    profile.runcall(run, loop, x0, method)
    calls = laws = 0
    for (file, _, fn), (_, ncalls, _, _, _) in pstats.Stats(profile).stats.items():
        if fn == "_compute_static_io":
            calls = ncalls
        if fn == "program" or (fn == "__call__" and file.endswith("laws.py")):
            laws = ncalls
    return calls, laws / max(calls, 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    arm = panda_model("task")
    A = np.asarray(arm.design_values(arm.state(PANDA_HOME), (2, 2, 2))[3])
    sigma = np.linalg.svd(A, compute_uv=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        cases = [("ZD", None, zd.zd_controller(arm, 10.0), "LSODA")]
        for eta in (2e2, 2e3, 2e4):
            ctrl = zd.zgd_controller(arm, 10.0, eta=eta)
            cases += [("ZGD", eta, ctrl, m) for m in ("LSODA", "BDF")]
    print(
        "| Panda task space, path, 2 s | CPU, s | / ZD | loop evaluations "
        "| laws per evaluation | max error, m | eta sigma^2, 1/s |\n"
        "| --- | ---: | ---: | ---: | ---: | ---: | --- |"
    )
    baseline = None
    for name, eta, ctrl, method in cases:
        loop, x0 = loop_of(arm, ctrl)
        cpu = []
        for _ in range(args.repeats):
            start = time.process_time()
            resp = run(loop, x0, method)
            cpu.append(time.process_time() - start)
        best = min(cpu)
        baseline = best if baseline is None else baseline
        calls, per = counts(loop, x0, method)
        error = max(np.max(np.abs(resp.outputs[f"e{i}"])) for i in (1, 2, 3))
        label = name if eta is None else f"{name}, eta {eta:g}, {method}"
        rates = "" if eta is None else ", ".join(f"{eta * s**2:.3g}" for s in sigma)
        print(
            f"| {label} | {best:.2f} | {best / baseline:.1f} | {calls} | {per:.2f} "
            f"| {error:.2e} | {rates} |"
        )


if __name__ == "__main__":
    main()
