"""Steady-state errors of the robust ZD family against the LQR tracker.

Run: ``PYTHONPATH=$PWD python benchmarks/robust_family.py`` (about a minute).
The flexible joint (``y1``) follows path1 ``pi sin(t)/4 + pi/4`` for 20 s:
nominal, a 0.5 V input disturbance from t = 0 and as a step at t = 10 s
(the study's scenario), and the study's +-20 % mismatch (``J_l`` x 1.2,
``K_s`` x 0.8). Printed: max |e| over [10, 20] s (the study's window) and
over [15, 20] s, and peak |u|.
"""

import numpy as np

import zdcontrol as zd

PLANT = zd.plants.flexible_joint()
PATH1 = "pi*sin(t)/4 + pi/4"
MISMATCH = {"J_l": 0.0059 * 1.2, "K_s": 1.61 * 0.8}
T = np.linspace(0.0, 20.0, 2001)


def controllers(lam=10.0, eta=1e-5):
    return {
        "ZD": zd.zd_controller(PLANT, lam),
        "IZD": zd.zd_controller(PLANT, lam, integral=True, name="izd"),
        "FTZD": zd.zd_controller(PLANT, lam, activation="sign-bi-power", name="ftzd"),
        "ZG": zd.zg_controller(PLANT, lam, eta=eta, delta=1.0),
        "RZD": zd.regularized_zd_controller(PLANT, lam, epsilon=1e3),
        "IZGD": zd.integral_zgd_controller(PLANT, lam, eta=eta),
        "LQR": zd.lqr_tracker(PLANT),
    }


SCENARIOS = {
    "nominal": ({}, None),
    "d=0.5 from 0": ({"d": 0.5}, None),
    "d=0.5 step at 10": ({"d": lambda t: np.where(t >= 10, 0.5, 0.0)}, None),
    "mismatch": ({}, MISMATCH),
}


def main():
    print(
        f"{'scenario':18s} {'controller':6s} {'max|e| 10-20':>13s} "
        f"{'max|e| 15-20':>13s} {'peak|u|':>9s}"
    )
    for sname, (inputs, params) in SCENARIOS.items():
        for cname, ctrl in controllers().items():
            loop = zd.closed_loop(
                PLANT, ctrl, zd.reference(PATH1, 4), disturbance=True, params=params
            )
            resp = zd.simulate(loop, T, inputs=inputs or {"d": 0.0})
            e, u = np.abs(resp.outputs[2]), np.abs(resp.outputs[3])
            print(
                f"{sname:18s} {cname:6s} {e[T >= 10].max():13.3e} "
                f"{e[T >= 15].max():13.3e} {u.max():9.3f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
