"""Generated C: compiled with the system compiler, called through ctypes,
compared with the Python law on 1000 seeded random states and references."""

import ctypes
import shutil
import subprocess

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
