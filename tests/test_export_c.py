"""Generated C: compiled with the system compiler, called through ctypes,
compared with the Python law on 1000 seeded random states and references."""

import ctypes
import shutil
import subprocess
import warnings

import numpy as np
import pytest

import zdcontrol as zd
from zdcontrol.digital import export_c, sampled

CC = shutil.which("cc") or shutil.which("gcc")
pytestmark = pytest.mark.skipif(
    CC is None,
    reason="no C compiler (cc or gcc) on PATH: the generated code cannot be built",
)

N_SAMPLES = 1000
#: float: 24-bit mantissa; the laws sum terms of size up to ~1e4 times the
#: result (c_4 x1 = 1e4 x1 against u ~ 1); measured max 1.2e-4 (double: 7e-13)
FLOAT_RTOL = 1e-3


def _build(tmp_path, block, name, precision="double"):
    c_file, h_file = export_c(block, tmp_path, name=name, precision=precision)
    lib_path = tmp_path / f"lib{name}.so"
    subprocess.run(
        [
            CC,
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-shared",
            "-fPIC",
            "-o",
            str(lib_path),
            str(c_file),
            "-lm",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    lib = ctypes.CDLL(str(lib_path))
    real = ctypes.c_double if precision == "double" else ctypes.c_float
    nparams = len(block.law.parameters) + 2  # the model's, dt, tol: all `real`
    params = (real * nparams)()
    lib[f"{name}_default_params"](params)
    law = lib[f"{name}_law"]
    law.restype = real
    law.argtypes = [ctypes.c_void_p, ctypes.POINTER(real), ctypes.POINTER(real), real]
    step = lib[f"{name}_step"]
    step.restype = ctypes.c_int
    return lib, params, law, step, real, h_file.read_text()


def _inputs(rng, n, nref):
    x = rng.uniform(-1.5, 1.5, size=(N_SAMPLES, n))
    yd = rng.uniform(-2.0, 2.0, size=(N_SAMPLES, nref))
    return x, yd


CASES = {
    "zd-linear": lambda: zd.zd_controller(zd.plants.flexible_joint(), 10),
    "zgd-nonlinear": lambda: zd.zgd_controller(
        zd.plants.flexible_joint(output="nonlinear"), 5, eta=10.0
    ),
    "gd-linear": lambda: zd.gd_controller(zd.plants.flexible_joint(), 10, eta=1e-5),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("precision", ["double", "float"])
def test_law_matches_python(tmp_path, case, precision):
    ctrl = CASES[case]()
    block = sampled(ctrl, 1e-3)
    name = case.replace("-", "_")
    _, params, law, _, real, header = _build(tmp_path, block, name, precision)
    assert f"int {name}_step(const {name}_params *p" in header
    nx, nref = 4, len(block.law.references)
    rng = np.random.default_rng(1605)
    x, yd = _inputs(rng, nx, nref)
    own = rng.uniform(-3, 3, size=N_SAMPLES)
    got, want = np.empty(N_SAMPLES), np.empty(N_SAMPLES)
    for i in range(N_SAMPLES):
        v = np.concatenate([x[i], yd[i]])
        got[i] = law(params, (real * nx)(*x[i]), (real * nref)(*yd[i]), own[i])
        if block.dynamic:  # python-control evaluates the continuous block
            want[i] = np.asarray(ctrl.dynamics(0.0, [own[i]], v))[0]
        else:
            want[i] = np.asarray(ctrl.output(0.0, [], v))[0]
    rel = np.abs(got - want) / np.abs(want)
    bound = 1e-12 if precision == "double" else FLOAT_RTOL
    assert np.max(rel) <= bound, (np.max(rel), np.argmax(rel))


@pytest.mark.parametrize("method", ["zoh", "euler", "taylor"])
def test_sampled_step_matches_python(tmp_path, method):
    ctrl = zd.zd_controller(zd.plants.flexible_joint(), 10)
    block = sampled(ctrl, 2e-3, method)
    name = f"fj_{method}"
    lib, params, _, step, real, _ = _build(tmp_path, block, name)
    ns = max(block.nstates, 1)
    c_state = (real * ns)()
    lib[f"{name}_init"](c_state)
    py_state = block.initial_vector()
    rng = np.random.default_rng(14)
    u = real()
    for k in range(200):
        t = k * 2e-3
        x = 0.1 * rng.normal(size=4) + [np.sin(t), 0.0, 0.0, 0.0]
        yd = [
            np.pi / 4 * (1 + np.sin(t)),
            np.pi / 4 * np.cos(t),
            -np.pi / 4 * np.sin(t),
            -np.pi / 4 * np.cos(t),
            np.pi / 4 * np.sin(t),
        ]
        status = step(params, (real * 4)(*x), (real * 5)(*yd), c_state, ctypes.byref(u))
        held, py_state = block.step(t, py_state, np.concatenate([x, yd]))
        assert status == 0
        assert u.value == pytest.approx(held, rel=1e-11, abs=1e-11)
    assert list(c_state)[: block.nstates] == pytest.approx(list(py_state), rel=1e-11)


def test_step_reports_the_singularity(tmp_path):
    plant = zd.plants.flexible_joint(output="nonlinear")
    with pytest.warns(zd.DBZWarning):
        ctrl = zd.zd_controller(plant, 5)
    _, params, _, step, real, _ = _build(tmp_path, sampled(ctrl, 1e-3), "dbz")
    u = real(123.0)
    # x1 = x3: a = 2 Km Kg (x1 - x3)/(Rm Jh) = 0, the DBZ set
    status = step(
        params,
        (real * 4)(0.3, 0.0, 0.3, 0.0),
        (real * 3)(0.1, 0, 0),
        None,
        ctypes.byref(u),
    )
    assert status == 1 and u.value == 123.0


# -- names: user text stays in comments, model names are renamed -----------------

#: Texts that would leave a C comment, or start a preprocessor line, if they
#: were printed as they are.
PAYLOADS = {
    "comment-end": "zd */ __attribute__((constructor)) static void evil(void) {} /*",
    "include": "zd\n#include <stdio.h>\nint injected;",
    "trigraph": "zd ??/\n*/ int injected; /*",
    "splice": "zd *\\\n/ int injected; /*",
    "line-separators": "zd\u2028*/ int injected;\u2029/*",
    "opener": "/* zd",
    "trailing-star": "zd *",
    "nul": "zd\0*/ int injected;",
    "define": "zd */\n#define zd_law evil\n/*",
}


def _payload_controller(text: str):
    """A ZD controller whose name, kind and plant's name are all ``text``."""
    base = zd.plants.flexible_joint()
    plant = zd.AffineSystem(
        list(base.states), list(base.f), base.G, base.h, dict(base.params), name=text
    )
    design = zd.zd_design(plant, 10)
    return zd.controller_block(
        design, -design.J / design.decoupling, kind=text, name=text
    )


def _preprocessed(c_file) -> str:
    """What the compiler sees: the source with the header, comments removed."""
    return subprocess.run(
        [CC, "-std=c99", "-E", "-P", str(c_file)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout


@pytest.fixture(scope="module")
def neutral(tmp_path_factory):
    folder = tmp_path_factory.mktemp("neutral")
    c_file, h_file = export_c(_payload_controller("plain"), folder, name="law")
    return _preprocessed(c_file), h_file.read_text().splitlines()


@pytest.mark.parametrize("payload", list(PAYLOADS))
def test_names_in_comments_cannot_leave_them(tmp_path, payload, neutral):
    code, plain_header = neutral
    block = sampled(_payload_controller(PAYLOADS[payload]), 1e-3)
    *_, header = _build(tmp_path, block, "law")  # -Wall -Wextra -pedantic -Werror
    assert _preprocessed(tmp_path / "law.c") == code  # the compiler sees no change
    lines = header.splitlines()
    assert len(lines) == len(plain_header)  # no line added to the comment
    changed = [a for a, b in zip(lines, plain_header, strict=True) if a != b]
    assert changed and all(a.startswith(" * ") for a in changed)


def _chain():
    # dx/dt of a chain whose states and parameters carry the generated code's
    # own names and the math library's: p, x, u, state, fabs, pow, own, ...
    return zd.AffineSystem(
        ["p", "x", "u", "state"],
        [
            "x",
            "u",
            "state",
            "-fabs*sin(p) - pow*x + cse_0*state - zd_g*u + yd*own*p",
        ],
        [0, 0, 0, "1 + zdv0_p*cos(p)**2"],
        "p",
        params={
            "fabs": 2.0,
            "pow": 0.5,
            "cse_0": 0.1,
            "zd_g": 0.2,
            "zdv0_p": 0.3,
            "yd": 0.7,
            "own": 0.4,
        },
        inputs=["F"],
        name="chain",
    )


def _cart_pole():
    # the textbook cart-pole (pole angle theta from hanging down), output p
    s = "sin(theta)"
    den = f"(m_c + m_p*{s}**2)"
    return zd.AffineSystem(
        ["p", "theta", "v", "omega"],
        [
            "v",
            "omega",
            f"m_p*{s}*(l*omega**2 + g*cos(theta))/{den}",
            f"(-m_p*l*omega**2*cos(theta)*{s} - (m_c + m_p)*g*{s})/(l*{den})",
        ],
        [0, 0, f"1/{den}", f"-cos(theta)/(l*{den})"],
        "p",
        params={"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81},
        inputs=["F"],
        name="cart_pole",
    )


@pytest.mark.parametrize("make", [_chain, _cart_pole], ids=["chain", "cart-pole"])
def test_model_names_of_the_generated_code_work(tmp_path, make):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", zd.ZeroDynamicsWarning)  # the cart-pole's
        ctrl = zd.zd_controller(make(), 5)
    block = sampled(ctrl, 1e-3)
    _, params, law, _, real, _ = _build(tmp_path, block, "plant_law")
    nx, nref = len(block.law.states), len(block.law.references)
    rng = np.random.default_rng(2024)
    x, yd = _inputs(rng, nx, nref)
    for i in range(200):
        got = law(params, (real * nx)(*x[i]), (real * nref)(*yd[i]), 0.0)
        want = np.asarray(ctrl.output(0.0, [], np.concatenate([x[i], yd[i]])))[0]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12)
