"""Simulation speed of a robot's ZD loop: 5 s of Panda tracking at rtol 1e-8.

The Panda of example-robot-data (7 arm joints, fingers locked) tracks a
smooth path (``0.2 sin t`` about a pose) from a state 0.05 rad off it, with
``zd.zd_controller(arm, 10)`` wired by ``zd.closed_loop`` and run by
``zd.simulate`` (rtol 1e-8, atol 1e-10; the loop's blocks are numeric
Python functions, so ``backend="auto"`` runs python-control's integrator),
in joint space (``y = q``) and in task space (the hand's position, the
self-motion damped). Each row gives the best CPU (process) time and the best
wall time over the repeats (the machine is shared: CPU time is what the run
costs), the right-hand-side evaluations of the loop and the time per
evaluation, and the share of the time spent in the blocks' own functions
(the rest is python-control's per-call overhead: signal routing through
``_compute_static_io``, the named-signal wrappers).

    python benchmarks/bench_robots_tracking.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
import warnings

import numpy as np

import zdcontrol as zd

ARM = [f"panda_joint{k}" for k in range(1, 8)]
Q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8])


def loop_of(frame):
    """The loop, its initial state and the simulate options."""
    arm = zd.plants.from_urdf(zd.plants.example_urdf("panda"), joints=ARM, frame=frame)
    x0 = arm.state(Q0 + 0.05)
    if frame is None:
        paths = [f"{q:.17g} + 0.2*sin(t)" for q in Q0]
    else:
        p = arm.output(arm.state(Q0))
        paths = [f"{p[0]:.17g} + 0.1*sin(t)", f"{p[1]:.17g} + 0.1*cos(t) - 0.1"]
        paths.append(f"{p[2]:.17g} + 0*t")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        ctrl = zd.zd_controller(arm, 10)
    return zd.closed_loop(arm, ctrl, zd.reference(paths, 2)), x0


def run(loop, x0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.FallbackWarning)
        return zd.simulate(loop, np.linspace(0, 5, 501), X0=x0, rtol=1e-8, atol=1e-10)


def block_share(loop, x0) -> tuple[int, float]:
    """``(loop evaluations, share of the time in the blocks' own functions)``.

    A loop evaluation is one call of python-control's ``_compute_static_io``
    (per right-hand side and per output); the blocks' own functions are the
    controller's law evaluation and the plant's update and output.
    """
    profile = cProfile.Profile()
    profile.runcall(run, loop, x0)
    stats = pstats.Stats(profile).stats
    total = sum(tt for _, _, tt, _, _ in stats.values())
    calls, ours = 0, 0.0
    for (file, _, fn), (_, ncalls, _, cum, _) in stats.items():
        if fn == "_compute_static_io":
            calls = ncalls
        if (fn == "evaluate" and file.endswith("block.py")) or (
            fn in ("update", "output") and file.endswith("robot.py")
        ):
            ours += cum
    return calls, ours / total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(
        "| Panda, 5 s, rtol 1e-8 | CPU, s | wall, s | loop evaluations | us each "
        "| in blocks |\n| --- | ---: | ---: | ---: | ---: | ---: |"
    )
    for label, frame in (("joint space", None), ("task space", "panda_hand_tcp")):
        loop, x0 = loop_of(frame)
        run(loop, x0)  # warm up
        cpu, wall = [], []
        for _ in range(args.repeats):
            c, w = time.process_time(), time.perf_counter()
            resp = run(loop, x0)
            cpu.append(time.process_time() - c)
            wall.append(time.perf_counter() - w)
        calls, share = block_share(loop, x0)
        error = np.max(np.abs(resp.outputs[loop.output_labels.index("e1")][-50:]))
        assert error < 1e-3, error
        print(
            f"| {label} | {min(cpu):.2f} | {min(wall):.2f} | {calls} | "
            f"{1e6 * min(cpu) / max(calls, 1):.0f} | {100 * share:.0f} % |"
        )


if __name__ == "__main__":
    main()
