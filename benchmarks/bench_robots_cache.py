"""Forward-kinematics passes of the task-space Panda loops (the kinematics cache).

A frame's kinematics (position, ``J v``, ``Jdot v``, ``J``) cost one
Pinocchio forward-kinematics pass per state; the model keeps the last
``KINEMATICS_CACHE`` states' results per thread. This runs the task-space
loops of ``bench_robots_zgd.py`` (the study's 2 s circle, ZD and ZGD ``eta
= 2e3``, LSODA) with a cache of one state (what it was) and of
``KINEMATICS_CACHE`` states, in the same process, the repeats interleaved:
per row the loop evaluations, the passes (deterministic) and the best CPU
time of each size over the repeats, with their ratio. The outputs must be
the same bit for bit.

    python benchmarks/bench_robots_cache.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
import warnings

import bench_robots_zgd as study

import zdcontrol as zd
from zdcontrol.analysis.robot_study import panda_model
from zdcontrol.model import robot_dynamics

SIZES = (1, robot_dynamics.KINEMATICS_CACHE)


class Counting:
    """A Pinocchio module with its ``forwardKinematics`` calls counted."""

    def __init__(self, pin):
        self._pin, self.passes = pin, 0

    def __getattr__(self, name):
        found = getattr(self._pin, name)
        if name != "forwardKinematics":
            return found

        def counted(*args):
            self.passes += 1
            return found(*args)

        return counted


def with_cache(size: int, arm, run):
    """``run()`` with a kinematics cache of ``size`` states, emptied first."""
    robot_dynamics.KINEMATICS_CACHE = size
    arm._local.kinematics = None
    return run()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    arm = panda_model("task")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.DBZWarning)
        laws = [("ZD", zd.zd_controller(arm, 10.0))]
        laws.append(("ZGD eta 2e3", zd.zgd_controller(arm, 10.0, eta=2e3)))
    print(
        "| Panda task space, study circle, 2 s | loop evaluations "
        "| passes, cache 1 | passes, cache 4 | CPU, s, cache 1 | CPU, s, cache 4 "
        "| ratio |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: |"
    )
    for name, ctrl in laws:
        loop, x0 = study.loop_of(arm, ctrl)
        calls, _ = study.counts(loop, x0, "LSODA")

        def run(loop=loop, x0=x0):
            return study.run(loop, x0, "LSODA")

        pin, passes, outputs = arm._pin, [], []
        for size in SIZES:
            counter = arm._pin = Counting(pin)
            outputs.append(with_cache(size, arm, run).outputs)
            passes.append(counter.passes)
        arm._pin = pin
        assert (outputs[0] == outputs[1]).all(), "the cache changed the numbers"
        cpu = {size: [] for size in SIZES}
        for _ in range(args.repeats):
            for size in SIZES:
                start = time.process_time()
                with_cache(size, arm, run)
                cpu[size].append(time.process_time() - start)
        best = [min(cpu[size]) for size in SIZES]
        print(
            f"| {name} | {calls} | {passes[0]} | {passes[1]} | {best[0]:.2f} "
            f"| {best[1]:.2f} | {best[1] / best[0]:.2f} |"
        )
    robot_dynamics.KINEMATICS_CACHE = SIZES[-1]


if __name__ == "__main__":
    main()
