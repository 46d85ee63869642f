"""Deriving a fused loop's Jacobian: the chain rule against sympy's own.

For each loop, the baseline is ``sympy.Matrix(F).jacobian(x)`` of the
expanded right-hand side, timed in the same process: the differentiation
alone, without the common subexpressions and the printing that the code
generator did on top of it before it differentiated through the common
subexpressions (so the ratio understates the gain);
:func:`zdcontrol.sim.codegen.jacobian` derives, reduces and prints. The
ratio is what counts (the machine is shared).

Run: ``python benchmarks/bench_jacobian.py``
"""

import time

import sympy as sp

import zdcontrol as zd
from zdcontrol.sim.codegen import jacobian
from zdcontrol.sim.fusion import Symbols, form_of


def _loops():
    joint = zd.plants.flexible_joint()
    yield (
        "flexible joint, ZD, lambda = 10 (4 states)",
        zd.closed_loop(joint, zd.zd_controller(joint, 10), zd.reference("sin(t)", 4)),
    )
    arm = zd.plants.two_link_arm()
    yield (
        "two-link arm, ZGD (6 states)",
        zd.closed_loop(
            arm,
            zd.zgd_controller(arm, 5, eta=1e3),
            zd.reference(["0.5*sin(t)", "0.3*sin(2*t)"], 2),
        ),
    )
    flex = zd.plants.flexible_joint_arm()
    lams = [[2.0, 3.0, 4.0, 5.0], [3.0, 4.0, 5.0, 6.0]]
    yield (
        "flexible two-link arm, ZD (8 states)",
        zd.closed_loop(
            flex,
            zd.zd_controller(flex, lams),
            zd.reference(["0.5*sin(t)", "0.3*sin(2*t)"], 4),
        ),
    )


def main():
    print(f"{'loop':<46s} {'sympy (s)':>10s} {'chain rule (s)':>15s} {'ratio':>7s}")
    for label, loop in _loops():
        syms = Symbols()
        form = form_of(loop, syms)
        params = list(syms.params.values())
        start = time.perf_counter()
        sp.Matrix(form.dynamics).jacobian(form.states)
        baseline = time.perf_counter() - start
        start = time.perf_counter()
        jacobian(form, params)
        chain = time.perf_counter() - start
        print(f"{label:<46s} {baseline:10.2f} {chain:15.2f} {baseline / chain:7.1f}")


if __name__ == "__main__":
    main()
