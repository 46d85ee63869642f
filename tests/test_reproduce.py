"""``zdcontrol reproduce``: its files, their schema, the paper's claims, CLI errors."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import made_once

from zdcontrol import ArgumentError, ArgumentTypeError, FigureError
from zdcontrol.cli import main
from zdcontrol.paper import FIGURES, SCENARIOS, parse_figures, reproduce
from zdcontrol.paper.reproduce import FIGURE_COST, output_files
from zdcontrol.paper.runner import FIGURE_RUNS

KEYS = [f"figure{n}" for n in range(3, 9)]
ENTRY_KEYS = {
    "title",
    "in_paper",
    "claim",
    "measured",
    "verdict",
    "why",
    "scenario",
    "errata",
    "png",
    "seconds",
    "summary",
}
REPO = Path(__file__).resolve().parents[1]


def _quick(out: Path) -> None:
    status = main(["reproduce", "--quick", "--jobs", "2", "--out", str(out)])
    assert status == 0


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    # one run per session, read by every xdist worker that runs these tests
    out = made_once(tmp_path_factory, "reproduce-quick", _quick)
    return out, json.loads((out / "results.json").read_text())


def _without_seconds(results: dict) -> dict:
    return {key: {**entry, "seconds": None} for key, entry in results.items()}


def test_one_process_gives_the_same_files_as_two(quick_run, tmp_path, capsys):
    # two of the figures made on two processes by the fixture, again in this one
    out, results = quick_run
    serial = tmp_path / "serial"
    argv = ["reproduce", "--quick", "--jobs", "1", "--figures", "4,6"]
    assert main([*argv, "--out", str(serial)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(" ")[3] for line in lines if line.startswith("  [")] == [
        "figure4",
        "figure6",
    ]
    again = json.loads((serial / "results.json").read_text())
    assert list(again) == ["figure4", "figure6"]
    assert _without_seconds(again) == _without_seconds(
        {key: results[key] for key in again}
    )
    for key in again:
        assert (serial / f"{key}.png").read_bytes() == (out / f"{key}.png").read_bytes()


def test_every_figure_has_a_cost_and_a_scenario():
    assert sorted(FIGURE_COST) == KEYS == list(SCENARIOS)
    assert [f"figure{n}" for n in FIGURES] == KEYS


@pytest.mark.parametrize(
    "args",
    [["--help"], ["reproduce", "--help"], ["reproduce", "--figures", "2"]],
    ids=" ".join,
)
def test_help_and_bad_arguments_load_neither_sympy_nor_control(args):
    code = (
        "import sys\n"
        "from zdcontrol.cli import main\n"
        "try:\n"
        f"    main({args!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        "print(sorted({'sympy', 'control', 'scipy', 'matplotlib'} & set(sys.modules)))"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.stdout.strip().splitlines()[-1] == "[]"


def _boom(scenario, quick):
    raise ValueError("boom")


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failing_figure_is_named(jobs, tmp_path, monkeypatch, capsys):
    # the workers are forked, so they see the patched figure (where the
    # platform forks; elsewhere the figure runs unpatched and this is skipped)
    if jobs > 1 and "fork" not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip("needs forked workers")
    monkeypatch.setitem(FIGURE_RUNS, "figure6", _boom)
    with pytest.raises(FigureError, match="figure6 failed: ValueError: boom"):
        reproduce(tmp_path / "o", figures=[3, 6], quick=True, jobs=jobs)
    status = main(
        [
            "reproduce",
            "--quick",
            "--figures",
            "6,3",
            "--jobs",
            str(jobs),
            "--out",
            str(tmp_path / "cli"),
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert err == [
        "zdcontrol reproduce: error: figure6 failed: ValueError: boom; run it alone "
        "with 'zdcontrol reproduce --figures 6 --jobs 1' to see the traceback"
    ]


def test_writes_every_promised_file(quick_run):
    out, _ = quick_run
    for key in KEYS:
        png = out / f"{key}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", key
        assert png.stat().st_size > 20_000, key
    report = (out / "report.md").read_text()
    assert "docs/errata.md" in report
    assert "not in the paper" in report
    for key in KEYS:
        assert f"## {key}" in report and f"({key}.png)" in report


def test_results_schema(quick_run):
    _, results = quick_run
    assert list(results) == KEYS
    for key, entry in results.items():
        assert ENTRY_KEYS <= set(entry), key
        assert entry["verdict"] in ("reproduced", "better", "not reproduced")
        assert entry["in_paper"] is True and entry["png"] == f"{key}.png"
        assert entry["why"] and entry["claim"] and entry["errata"]
        assert entry["scenario"]["reasons"] and entry["scenario"]["quick"] is True
    for key in ("figure6", "figure7", "figure8"):
        feas = results[key]["feasibility"]
        assert feas["output_lower_bound"] == 0.0
        assert all(a < b for a, b in feas["infeasible_intervals"])
    for key in ("figure7", "figure8"):
        variant = results[key]["feasible_variant"]
        assert variant["in_paper"] is False


@pytest.mark.parametrize("key", ["figure3", "figure5"])
def test_zd_residual_claim_and_gd_slower(quick_run, key):
    _, results = quick_run
    m = results[key]["measured"]
    assert m["zd"]["max_residual_after_transient"] <= 1e-5
    zd_time = m["zd"]["convergence_time"]
    gd_time = m["gd"]["convergence_time"]  # None: never within the horizon
    assert zd_time is not None and zd_time < 3.0
    assert gd_time is None or gd_time > zd_time
    assert (
        m["gd"]["max_residual_after_transient"]
        > 100 * m["zd"]["max_residual_after_transient"]
    )
    # The steady-state residual is integration error: looser tolerance, larger.
    by_rtol = m["zd_residual_by_rtol"]
    assert by_rtol["0.001"] > by_rtol["1e-06"] > by_rtol["1e-09"]


def test_figure4_larger_lambda_converges_faster(quick_run):
    _, results = quick_run
    m = results["figure4"]["measured"]
    per = m["per_lambda"]
    assert m["n_initial"] == len(per["5"]["convergence_times"]) >= 8
    assert per["10"]["median"] < per["5"]["median"]
    # Measured times agree with Theorem 2's closed-form error on the sample grid.
    dt = results["figure4"]["scenario"]["solver"]["dt"]
    for v in per.values():
        assert v["max_abs_difference_to_closed_form"] <= dt + 1e-12


def test_figure6_zd_fails_before_the_path_leaves_the_range(quick_run):
    _, results = quick_run
    m = results["figure6"]["measured"]
    assert m["status"] == "singular"
    # cos(0.2 pi t) = 0 at t = 2.5: the path reaches 0, y2 = 0 needs x1 = x3 = 0.
    horizon = results["figure6"]["scenario"]["horizon"]
    assert m["first_infeasible_interval"] == pytest.approx([2.5, min(7.5, horizon)])
    assert 2.0 < m["singularity"]["t"] < 2.5
    assert m["case"] == 2 and m["dbz_set"] == ["Eq(x1, x3)"]


def test_figures7_8_feasibility_and_theorem3(quick_run):
    _, results = quick_run
    horizon = results["figure7"]["scenario"]["horizon"]
    assert horizon == 10.0
    f7 = results["figure7"]["feasibility"]["infeasible_intervals"]
    f8 = results["figure8"]["feasibility"]["infeasible_intervals"]
    assert len(f7) == len(f8) == 1
    assert f7[0] == pytest.approx([2.5, 7.5])
    assert f8[0] == pytest.approx([2 * math.pi, horizon])
    for key in ("figure7", "figure8"):
        th = results[key]["feasible_variant"]["measured"]["theorem3"]
        assert th["max_abs_error_after_transient"] <= th["bound"]
        assert th["bound"] == pytest.approx(th["bound_from_corrected_formula"])
        assert th["bound_as_printed"] == pytest.approx(2 * th["bound"])


def test_parse_figures():
    assert parse_figures(None) == [3, 4, 5, 6, 7, 8]
    assert parse_figures("8, figure3,3") == [3, 8]
    for bad in ("9", "3,x", ""):
        with pytest.raises(ValueError, match="unknown figure"):
            parse_figures(bad)


def test_cli_unknown_figure(tmp_path, capsys):
    status = main(["reproduce", "--figures", "3,9", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and "unknown figure '9'" in err
    assert not (tmp_path / "o").exists()


def test_cli_unwritable_out_dir(tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    status = main(["reproduce", "--figures", "3", "--out", str(blocker / "sub")])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and "zdcontrol reproduce: error:" in err
    assert "--out: cannot write into" in err and "cannot be created" in err


@pytest.mark.parametrize("module", ["zdcontrol.cli", "zdcontrol"])
def test_console_entry_point_unknown_figure(tmp_path, module):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run(
        [sys.executable, "-m", module, "reproduce", "--figures", "2"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
    assert "unknown figure" in proc.stderr


#: Bad arguments: each is a usage error (status 2, one line), found before
#: anything runs. Non-ASCII digits pass str.isdigit() (and int() reads them).
BAD_ARGUMENTS = [
    (["--figures", "²"], "unknown figure '²'"),
    (["--figures", "３"], "unknown figure '３'"),
    (["--figures", "٣"], "unknown figure '٣'"),
    (["--figures", "3,²"], "unknown figure '²'"),
    (["--figures", ""], "unknown figure ''"),
    (["--figures", ","], "unknown figure ''"),
    (["--figures", "3.0"], "unknown figure '3.0'"),
    (["--figures", "-3"], "unknown figure '-3'"),
    (["--figures", "+3"], "unknown figure '+3'"),
    (["--figures", "3 4"], "unknown figure '3 4'"),
    (["--figures", "1_0"], "unknown figure '1_0'"),
    (["--out", ""], "not a usable path"),
    (["--out", "a\0b"], "not a usable path"),
    (["--quick=yes"], "ignored explicit argument"),
    (["--force=no"], "ignored explicit argument"),
    (["--jobs", "0"], "--jobs must be a positive integer, got '0'"),
    (["--jobs", "-2"], "--jobs must be a positive integer, got '-2'"),
    (["--jobs", "1.5"], "--jobs must be a positive integer, got '1.5'"),
    (["--jobs", "２"], "--jobs must be a positive integer, got '２'"),
]


@pytest.mark.parametrize(
    "args, fragment", BAD_ARGUMENTS, ids=[repr(a) for a, _ in BAD_ARGUMENTS]
)
def test_cli_bad_arguments_are_usage_errors(
    args, fragment, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    for key in KEYS:
        monkeypatch.setitem(FIGURE_RUNS, key, _fail_if_called)
    status = main(["reproduce", "--out", str(tmp_path / "o"), *args])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and fragment in err
    assert list(tmp_path.iterdir()) == []


def _fail_if_called(*args, **kwargs):  # pragma: no cover - fails the test
    raise AssertionError("reproduce ran although its arguments were bad")


@pytest.mark.parametrize(
    "kwargs, cls, fragment",
    [
        ({"figures": [3.0]}, ArgumentTypeError, "got float 3.0"),
        ({"figures": [True]}, ArgumentTypeError, "got bool True"),
        ({"figures": 3}, ArgumentTypeError, "must be a list of figure numbers"),
        ({"figures": ["3"]}, ArgumentTypeError, "got str '3'"),
        ({"figures": [9]}, ArgumentError, "unknown figure(s) [9]"),
        ({"figures": "3,²"}, ArgumentError, "unknown figure '²'"),
        ({"quick": "no"}, ArgumentTypeError, "quick must be True or False"),
        ({"jobs": 0}, ArgumentError, "jobs must be at least 1, got 0"),
        ({"jobs": 2.0}, ArgumentTypeError, "got float 2.0"),
        ({"jobs": True}, ArgumentTypeError, "got bool True"),
    ],
)
def test_reproduce_refuses_bad_arguments_before_running(
    kwargs, cls, fragment, tmp_path, monkeypatch
):
    monkeypatch.setitem(FIGURE_RUNS, "figure3", _fail_if_called)
    with pytest.raises(cls) as info:
        reproduce(tmp_path / "o", **{"figures": [3], **kwargs})
    assert fragment in str(info.value)
    assert not (tmp_path / "o").exists()


def test_figures_as_a_string():
    assert output_files("8,figure3") == [
        "figure3.png",
        "figure8.png",
        "results.json",
        "report.md",
    ]
