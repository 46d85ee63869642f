"""The teaching notebooks: stored with their outputs, and those outputs hold.

Each notebook is executed again in a fresh kernel (``tests/notebook_runner.py``,
the same runner that refreshes the stored outputs) and

- no cell raises, and it still draws figures;
- the text outputs equal the stored ones, numbers within the precision they
  were printed with (``same_text``): a drift means the code changed what the
  notebook teaches — refresh with ``python -m tests.notebook_runner`` after
  checking the new numbers;
- the facts the text relies on hold: ``CHECKS`` (below) run in the executed
  notebook's kernel and read its variables; they replace the ``assert``
  statements the teaching cells no longer carry.

The static tests need no kernel: outputs stored, no bare ``assert``, the
public API only (``import zdcontrol as zd``), signals read by name, no path
or timing in an output. Under pytest-xdist the notebooks run in parallel, one
test each; Ctrl-C stops the run.
"""

import ast
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from notebook_runner import NOTEBOOKS, execute

IDS = [p.stem for p in NOTEBOOKS]
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
#: Values below this are solver noise: two of them match whatever they are.
NOISE = 1e-9

#: Per notebook: statements run after its last cell, in its kernel.
CHECKS = {
    "01_lie_derivatives": """
assert (rd1.degree, rd1.case) == (4, 1)
# a1 = Ks Km Kg / (Rm Jh Jl), Table 1's values
assert abs(a1 - 1.61 * 0.00767 * 70 / (2.6 * 0.0021 * 0.0059)) < 1e-6
assert (rd2.degree, rd2.case) == (2, 2)
assert (rd_hub.degree, rd_hub.case) == (2, 1)
expected = [Kg**2 / Ks**2, 2, 2, 2]  # errata: K_s^2 for K_g^2, the dropped factor 2
pairs = zip(ratios.values(), expected, strict=True)
assert all(sp.simplify(r - e) == 0 for r, e in pairs)
""",
    "02_zd_linear_output": """
m3 = zd.tracking_metrics(fig3_zd, t_transient=5.0)
assert m3.max_error < 1e-5  # the paper's claim: about 1e-5
assert zd.tracking_metrics(fig3_gd, t_transient=5.0).max_error > 0.1  # GD never settles
assert np.median(settling[10.0]) < np.median(settling[5.0])
assert gap < 1e-7  # Theorem 2: the closed form
assert 7 < -slope < 10
assert np.max(np.abs(exact.outputs["e"])) < 1e-8
""",
    "03_dbz_and_zgd": """
assert 2.0 < failure.t < 2.6 and r6.outcome.status == "singular"
# the closed-form zeros: cos(0.2 pi t) at 2.5 + 5k, sin(0.1 pi t) at 10k,
# sin(t/2) at 2 pi k
spans1 = [(2.5, 7.5), (10, 12.5), (17.5, 20)]
assert np.allclose(INFEASIBLE["y2d,s1"], spans1, atol=2e-3)
spans2 = [(2 * np.pi, 4 * np.pi), (6 * np.pi, 20)]
assert np.allclose(INFEASIBLE["y2d,s2"], spans2, atol=2e-3)
assert all(r.outcome.status != "ok" for r in zgd_runs.values())
assert all(r.outcome.status == "ok" for r in feasible_runs.values())
assert all(measured <= limit for measured, limit in theorem3.values())
assert sp.simplify(bound / printed) == sp.Rational(1, 2)  # Theorem 3: half the printed
""",
    "04_comparison_pid_lqr": """
assert max_error.loc["ZD", "path1"] < 1e-6 < max_error.loc["LQR", "path1"]
assert max_error.loc["LQR", "mismatch"] < max_error.loc["ZD", "mismatch"]
assert max_error.loc["LQR", "disturbance"] < max_error.loc["ZD", "disturbance"]
assert (table.status == "ok").all()
""",
    "05_bring_your_own_plant": """
assert metrics.max_error < 1e-5
M_, m_, l_, g_ = 1.0, 0.2, 0.5, 9.81  # upright cart-pole: +-sqrt(g (M + m) / (M l))
assert np.isclose(poles[-1], np.sqrt(g_ * (M_ + m_) / (M_ * l_)), rtol=1e-6)
assert rd_tip.degree == 2
""",
    "06_to_the_board": """
assert e_board < 3 * q  # the encoder, not the controller, sets the floor
assert cc is None or worst < 1e-10
assert 5 < errors[4e-3] / errors[2e-3] < 11  # O(T^3): a ratio near 8
""",
    "07_robust_zd": """
assert abs(disturbed.outputs["e"][-1] - a * 0.5 / 1e4) < 1e-6  # a d / lambda^4
assert abs(r_d.outputs["e"][-1]) < 1e-6  # integral action absorbs d
assert t_hit <= bound
assert same
assert abs(float(e_inf.subs({a_: a, k_: 0.1, lam_: 10})) - a * 0.1 / 1e5) < 1e-12
""",
    "08_two_joint_arm": """
for _ in range(3):
    q, dq, yd = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-1, 1, (2, 3))
    tau = np.asarray(ctrl.output(0, [], np.concatenate([q, dq, yd[0], yd[1]])), float)
    e, de = q - yd[:, 0], dq - yd[:, 1]
    ct_law = M(q[1]) @ (yd[:, 2] - Kd @ de - Kp @ e) + C(q[1], *dq) @ dq + grav(*q)
    assert np.allclose(tau, ct_law, rtol=1e-10)  # computed torque, typed from the book
assert z_arm.dimension == 0
assert vrd.degrees == (2, 2) and fvrd.degrees == (4, 4)
""",
    "09_robot_arms": """
# ZD: each error follows e'' + 2 lam e' + lam^2 e = 0 (the arm starts at rest)
out = responses["ZD"].outputs
err0 = np.array([out[f"e{i}"][0] for i in (1, 2, 3)])
rate = -0.1 * np.pi * np.array([-np.sin(phi0), np.cos(phi0), 0.0])
for i in range(3):
    cf = (err0[i] + (rate[i] + 10 * err0[i]) * T) * np.exp(-10 * T)
    assert np.max(np.abs(out[f"e{i + 1}"] - cf)) < 1e-7
assert worst["ZD"] < 1e-4 and min(worst["PID"], worst["LQR"]) > 1e-2
# the stretched-elbow radius from the UR5's link lengths, checked on the URDF
R_ = np.hypot(0.425 + 0.39225, 0.13585 - 0.1197)
S_ = np.array([0.0, 0.0, 0.089159])
assert abs(np.linalg.norm(arm.output(arm.state([0.3, -0.7, 0.0])) - S_) - R_) < 1e-12
ts = np.linspace(0, 1, 100001)
ang = np.pi * ts + phi0
xy = np.hypot(c2[0] + 0.1 * np.cos(ang), c2[1] + 0.1 * np.sin(ang))
dist = np.hypot(xy, c2[2] - S_[2])
assert abs(dist.max() - R_) < 1e-9  # the pushed circle touches the sphere
assert runs["ZD"].outcome.status == "singular"
assert abs(failure.t - ts[np.argmax(dist)]) < 1e-3 and abs(failure.x[2]) < 1e-3
assert arm.conditioning(failure.x).singular_values[-1] < 1e-3 * sigma_min["ZD"][0]
for label, bound in (("ZGD", 1e-2), ("ZG", 1e-4)):
    o = runs[label].outputs
    assert runs[label].outcome.status == "ok"
    assert max(np.abs(o[n]).max() for n in arm.inputs) < 150  # the UR5's limits
    assert max(np.abs(o[f"e{i}"]).max() for i in (1, 2, 3)) < bound
# exercise 1: cos(pi t + phi0 - psi) = (R^2 - |c2 - S|^2 - r^2) / (2 r |c2_xy|)
psi, d2 = np.arctan2(c2[1], c2[0]), np.sum((c2 - S_) ** 2)
ratio = (R_**2 - d2 - 0.12**2) / (2 * 0.12 * np.hypot(c2[0], c2[1]))
assert abs(t1 - (psi - phi0 - np.arccos(ratio)) / np.pi) < 1e-9
""",
}


def code_cells(nb):
    return [c for c in nb.cells if c.cell_type == "code"]


def texts(nb) -> list[str]:
    """The text outputs of each code cell: its reprs, then each stream joined."""
    found = []
    for cell in code_cells(nb):
        streams = {}  # a kernel may split one stream into several outputs
        for out in cell.outputs:
            if out.output_type == "stream":
                streams[out.name] = streams.get(out.name, "") + out.text
            elif out.output_type in ("execute_result", "display_data"):
                for kind in ("text/plain", "text/latex", "text/markdown"):
                    if kind in out.data and "image/png" not in out.data:
                        found.append(out.data[kind])
        found.extend(streams[name] for name in sorted(streams))
    return found


def _unit(token: str) -> float:
    """The value of one unit in the last digit printed in ``token``."""
    mantissa, _, exponent = token.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def same_text(old: str, new: str) -> str | None:
    """None when ``new`` equals ``old`` up to the printed precision, else why.

    The words must be equal; a number printed with a decimal point or an
    exponent may move by two units of its last digit (or 1e-6 of itself), two
    numbers below ``NOISE`` match; integers must be equal.
    """
    if NUMBER.split(old) != NUMBER.split(new):
        return f"the words changed:\n{old!r}\n{new!r}"
    for a, b in zip(NUMBER.findall(old), NUMBER.findall(new), strict=True):
        x, y = float(a), float(b)
        if re.fullmatch(r"[-+]?\d+", a):
            if a != b:
                return f"{a} became {b}"
            continue
        if abs(x) < NOISE and abs(y) < NOISE:
            continue
        if abs(x - y) > max(2 * _unit(a), 1e-6 * abs(x)):
            return f"{a} became {b}"
    return None


@pytest.mark.parametrize(
    ("old", "new", "ok"),
    [
        ("max |e| = 1.4e-09 rad", "max |e| = 1.5e-09 rad", True),
        ("max |e| = 1.4e-05 rad", "max |e| = 1.9e-05 rad", False),
        ("median 2.97 s", "median 2.98 s", True),
        ("median 2.97 s", "median 3.10 s", False),
        ("24 of 24 runs", "23 of 24 runs", False),
        ("gap 3e-11", "gap 8e-12", True),
        ("Case 1", "Case 2", False),
        ("relative degree 4", "relative order 4", False),
    ],
)
def test_same_text(old, new, ok):
    assert (same_text(old, new) is None) == ok


def test_the_notebooks_are_there():
    assert [p.stem[:2] for p in NOTEBOOKS] == [
        "01",
        "02",
        "03",
        "04",
        "05",
        "06",
        "07",
        "08",
        "09",
    ]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_is_stored_with_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    cells = code_cells(nb)
    assert all(c.execution_count is not None for c in cells), (
        f"{path.name}: store it executed (python -m tests.notebook_runner)"
    )
    assert any("image/png" in o.get("data", {}) for c in cells for o in c.outputs)
    assert all(o.output_type != "error" for c in cells for o in c.outputs)
    assert path.stat().st_size < 1_500_000, f"{path.name}: keep the figures small"
    for text in texts(nb):
        assert not re.search(r"(/tmp/|/home/|/work/|/Users/|[A-Z]:\\\\)", text), text
        assert not re.search(r"\b\d+(\.\d+)? ?(ms|seconds)\b.*(compile|wall)", text), (
            text
        )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_teaching_cells_use_the_public_api(path):
    nb = nbformat.read(path, as_version=4)
    for cell in code_cells(nb):
        source = "\n".join(
            line for line in cell.source.splitlines() if not line.startswith("%")
        )
        tree = ast.parse(source)
        for node in ast.walk(tree):
            assert not isinstance(node, ast.Assert), (
                f"{path.name}: a bare assert in a teaching cell; move it to CHECKS"
            )
            if isinstance(node, ast.ImportFrom):
                assert not (node.module or "").startswith("zdcontrol"), (
                    f"{path.name}: from {node.module} import ...: use zd.<name>"
                )
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert alias.name != "zdcontrol" or alias.asname == "zd"
                    assert not alias.name.startswith("zdcontrol."), alias.name
        assert "output_labels, " not in cell.source, (
            f"{path.name}: read signals by name, resp.outputs['e']"
        )
        assert "X0=" not in cell.source, f"{path.name}: spell it initial_state="


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_runs_and_its_numbers_hold(path):
    stored = nbformat.read(path, as_version=4)
    nb = nbformat.read(path, as_version=4)
    check = CHECKS.get(path.stem)
    if check:
        nb.cells.append(nbformat.v4.new_code_cell(check))
    execute(nb)
    if check:
        nb.cells.pop()
    assert any(
        "image/png" in o.get("data", {}) for c in code_cells(nb) for o in c.outputs
    )
    old, new = texts(stored), texts(nb)
    assert len(old) == len(new), (
        f"{path.name}: {len(old)} text outputs became {len(new)}"
    )
    drift = [why for a, b in zip(old, new, strict=True) if (why := same_text(a, b))]
    assert drift == [], (
        f"{path.name}: stored outputs drifted (check, then refresh with "
        f"python -m tests.notebook_runner {path.stem[:2]}): {drift}"
    )


def test_ctrl_c_stops_the_run(tmp_path):
    """SIGINT during a cell ends the runner with KeyboardInterrupt."""
    started = tmp_path / "started"
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell(f"open({str(started)!r}, 'w').close()"),
        nbformat.v4.new_code_cell("import time\ntime.sleep(600)"),
    ]
    path = tmp_path / "sleeps.ipynb"
    nbformat.write(nb, path)
    script = (
        "import sys, nbformat\n"
        "from notebook_runner import execute\n"
        f"execute(nbformat.read({str(path)!r}, as_version=4))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parent))
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        for _ in range(1200):  # the kernel starts within a minute
            if started.exists() or proc.poll() is not None:
                break
            time.sleep(0.05)
        assert started.exists(), proc.communicate(timeout=60)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode != 0
    assert "KeyboardInterrupt" in err, err
