"""Shared fixtures: the paper's plant with both outputs.

Under pytest-xdist every worker gets a numba cache of its own (a
subdirectory of the user's cache, kept between runs), so that two workers
never write the same cache file at the same time. An expensive result that
several workers read (a quick ``zdcontrol reproduce`` run) is made once per
session by :func:`made_once`, whichever worker asks first.
"""

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from filelock import FileLock

from zdcontrol.plants import TABLE1, flexible_joint
from zdcontrol.sim.loader import cache_dir


def _worker_cache() -> None:
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    root = cache_dir() if worker else None
    if root is not None:
        os.environ["ZDCONTROL_CACHE_DIR"] = os.path.join(root, f"pytest-{worker}")


_worker_cache()


def made_once(
    factory: pytest.TempPathFactory, name: str, make: Callable[[Path], None]
) -> Path:
    """The directory ``name`` filled by ``make`` once for the whole session.

    Under pytest-xdist the workers share their base temporary directory's
    parent: the first worker to ask runs ``make(directory)`` under a file
    lock, the others wait and read what it wrote. Without xdist it is a
    plain temporary directory. A ``make`` that raises leaves nothing behind,
    so the next worker runs it again (and fails the same way).
    """
    base = factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    directory, done = root / name, root / f"{name}.done"
    with FileLock(str(root / f"{name}.lock")):
        if not done.exists():
            make(directory)
            done.touch()
    return directory


@pytest.fixture(scope="session")
def fj_linear():
    return flexible_joint()


@pytest.fixture(scope="session")
def fj_nonlinear():
    return flexible_joint(output="nonlinear")


@pytest.fixture(scope="session")
def table1():
    return dict(TABLE1)


@pytest.fixture(scope="session")
def fj_symbols(fj_linear):
    """States and parameters by name, as used in the plant."""
    names = {s.name: s for s in fj_linear.states}
    names |= {p.name: p for p in fj_linear.params}
    return names


@pytest.fixture
def rng():
    return np.random.default_rng(20231605)


def hand_rhs(x, u, p):
    """Eq. (17) typed by hand from the paper, numerically."""
    x1, x2, x3, x4 = x
    kb = p["K_m"] ** 2 * p["K_g"] ** 2 / (p["R_m"] * p["J_h"])
    ki = p["K_m"] * p["K_g"] / (p["R_m"] * p["J_h"])
    mgh = p["m"] * p["g"] * p["h"]
    return np.array(
        [
            x2,
            p["K_s"] / p["J_h"] * x3 - kb * x2 + ki * u,
            x4,
            -p["K_s"] / p["J_h"] * x3
            + kb * x2
            - ki * u
            - p["K_s"] / p["J_l"] * x3
            + mgh / p["J_l"] * np.sin(x1 + x3),
        ]
    )


def simplify_zero(expr) -> bool:
    return sp.simplify(sp.expand_trig(sp.expand(expr))) == 0


def eq23_bracket(s):
    """The bracket of the paper's eq. (23), typed from the paper.

    The derivation gives ``L_f^2 h2 = 2 * eq23_bracket`` (see docs/errata.md).
    """
    x1, x2, x3, x4 = s["x1"], s["x2"], s["x3"], s["x4"]
    Ks, Jh, Jl = s["K_s"], s["J_h"], s["J_l"]
    kb = s["K_m"] ** 2 * s["K_g"] ** 2 / (s["R_m"] * Jh)
    return (
        x2**2
        + x4**2
        + Ks / Jh * x1 * x3
        - kb * x1 * x2
        - (Ks / Jh + Ks / Jl) * x3**2
        + kb * x2 * x3
        + s["m"] * s["g"] * s["h"] / Jl * x3 * sp.sin(x1 + x3)
    )
