"""Evaluation speed of the URDF robot model on the Panda (7 joints).

Times, per call from Python, the design terms and the exact solve of the ZD
equation (computed torque) in joint and task space, and one ZD law
evaluation (chain, reference terms, solve), with Pinocchio's own RNEA and
ABA on the same model beside them. Times are the best CPU (process) time
per call over the repeats, so that other processes on a shared machine do
not count; each row is also given as a ratio to RNEA measured in the same
process. Targets of the issue: a ZD law evaluation <= 20 us in
joint space, <= 50 us in task space.

    python benchmarks/bench_robots.py [--repeats 7] [--number 2000]

The ``checked`` rows are the public methods (they check the state); the
``unchecked`` rows the internal calls the plant and controller blocks make.
"""

from __future__ import annotations

import argparse
import time
import timeit

import numpy as np
import pinocchio as pin

import zdcontrol as zd

ARM = [f"panda_joint{k}" for k in range(1, 8)]


def zd_law(model, x, reference, checked: bool):
    """One ZD law evaluation: ``a* = yd2 - c1 (dy - yd1) - c0 (y - yd0)``, solve.

    ``reference = (yd0, yd1, yd2)``; ``c1 = 20``, ``c0 = 100`` (lambdas 10, 10).
    """
    yd0, yd1, yd2 = reference
    if checked:
        chain = model.chain(x)
        y, dy = chain[:, 0], chain[:, 1]
        return model.inverse_dynamics(x, yd2 - 20.0 * (dy - yd1) - 100.0 * (y - yd0))
    y, dy = model._chain(x)
    wanted = yd2 - 20.0 * (dy - yd1) - 100.0 * (y - yd0)
    return model._inverse_dynamics(x, wanted, "acceleration", 1.0)


def uncached(model, fn):
    """``fn`` with the model's per-state kinematics cache dropped first.

    In a simulation every law evaluation sees a new state; the cache only
    serves the chain and the solve of the same evaluation.
    """

    def call():
        model._local.kinematics = None
        return fn()

    return call


def best(fn, number: int, repeats: int) -> float:
    """Best CPU time per call (process time: the machine is shared)."""
    runs = timeit.repeat(fn, number=number, repeat=repeats, timer=time.process_time)
    return min(runs) / number


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--number", type=int, default=2000)
    args = parser.parse_args()
    path = zd.plants.example_urdf("panda")
    joint = zd.plants.from_urdf(path, joints=ARM)
    task = zd.plants.from_urdf(path, joints=ARM, frame="panda_hand_tcp")
    rng = np.random.default_rng(0)
    x = joint.state([0.1, -0.4, 0.2, -2.0, 0.1, 1.8, 0.3], rng.uniform(-0.5, 0.5, 7))
    model, data = joint.pin_model, joint.pin_model.createData()
    q, v, a = x[:7], x[7:], rng.standard_normal(7)
    yd_joint = (joint.positions(x) + 0.01, v.copy(), a)
    yd_task = (task.output(x) + 0.01, np.zeros(3), np.zeros(3))
    rows = [
        ("pin.rnea (baseline)", lambda: pin.rnea(model, data, q, v, a)),
        ("pin.aba", lambda: pin.aba(model, data, q, v, a)),
        ("joint: design_terms, checked", lambda: joint.design_terms(x)),
        ("joint: design_terms, unchecked", lambda: joint._terms(x)),
        ("joint: inverse_dynamics, checked", lambda: joint.inverse_dynamics(x, a)),
        (
            "joint: inverse_dynamics, unchecked",
            lambda: joint._inverse_dynamics(x, a, "acceleration", 1.0),
        ),
        ("joint: ZD law, checked", lambda: zd_law(joint, x, yd_joint, True)),
        ("joint: ZD law, unchecked", lambda: zd_law(joint, x, yd_joint, False)),
        ("task: design_terms, checked", lambda: task.design_terms(x)),
        ("task: design_terms, unchecked", lambda: task._terms(x)),
        (
            "task: inverse_dynamics (acceleration), unchecked",
            lambda: task._inverse_dynamics(x, a[:3], "acceleration", 1.0),
        ),
        (
            "task: inverse_dynamics (torque), unchecked",
            lambda: task._inverse_dynamics(x, a[:3], "torque", 1.0),
        ),
        ("task: ZD law, checked", lambda: zd_law(task, x, yd_task, True)),
        ("task: ZD law, unchecked", lambda: zd_law(task, x, yd_task, False)),
        ("plant right-hand side (ABA), unchecked", lambda: joint._rhs(x, a)),
    ]
    times = {
        label: best(uncached(task, fn), args.number, args.repeats) for label, fn in rows
    }
    base = times["pin.rnea (baseline)"]
    print("| call (Panda, 7 joints) | time, us | / RNEA |\n| --- | ---: | ---: |")
    for label, seconds in times.items():
        print(f"| {label} | {seconds * 1e6:.1f} | {seconds / base:.1f} |")


if __name__ == "__main__":
    main()
