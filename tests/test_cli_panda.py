"""``zdcontrol panda``: the Panda study from the command line, files checked first."""

from __future__ import annotations

import json
import os

import pandas as pd
import pytest

from zdcontrol.base.files import MANIFEST
from zdcontrol.cli import main
from zdcontrol.paper.panda import panda_files

SECRET = b"not zdcontrol's"


@pytest.fixture
def out(tmp_path):
    path = tmp_path / "panda"
    path.mkdir(mode=0o700)
    return path


SCENARIOS = ("hold", "path", "payload", "disturbance")


def test_the_files_of_each_space():
    for space in ("joint", "task"):
        assert panda_files(space) == [
            f"panda_{space}.csv",
            f"panda_{space}.md",
            *(f"panda_{space}_{s}.png" for s in SCENARIOS),
        ]


def test_panda_writes_the_table_the_page_and_the_plots(out, capsys):
    # task space: 3 outputs, so 9 axes per plot (joint space: 21, slow to draw)
    args = ["panda", "--out", str(out), "--space", "task", "--t-final", "0.05"]
    assert main([*args, "--controllers", "ZD"]) == 0
    names = panda_files("task")
    for name in names:
        assert (out / name).is_file()
    assert (out / "panda_task_hold.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = pd.read_csv(out / "panda_task.csv")
    assert table.scenario.tolist() == list(SCENARIOS)
    assert set(table.controller) == {"ZD"} and set(table.status) == {"ok"}
    # ZD from rest on the hold: the hand stays where it is
    assert table.loc[table.scenario == "hold", "max_error"].item() < 1e-10
    page = (out / "panda_task.md").read_text()
    assert "t_final=0.05" in page and "| ZD | hold | ok |" in page
    assert set(json.loads((out / MANIFEST).read_text())["files"]) == set(names)
    printed = capsys.readouterr().out
    assert "| ZD | disturbance | ok |" in printed and "iae[1]" not in printed


@pytest.mark.parametrize(
    "args, message",
    [
        (["--controllers", "ZD,FOO"], "unknown controller(s) ['FOO']"),
        (["--controllers", "RZD"], "choose among ['ZD', 'ZGD', 'PID', 'LQR']"),
        (["--space", "task", "--controllers", "PID"], "'ZD', 'ZGD', 'RZD', 'LQR'"),
        (["--t-final", "-1"], "--t-final must be a positive number"),
        (["--t-final", "nan"], "--t-final must be a positive number"),
        (["--space", "cartesian"], "invalid choice: 'cartesian'"),
        (["--speed", "2"], "unrecognized arguments: --speed 2"),
    ],
)
def test_bad_arguments_stop_before_anything_runs(out, capsys, args, message):
    assert main(["panda", "--out", str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not any(out.iterdir())


def test_a_file_zdcontrol_did_not_write_is_refused_and_a_link_is_not_followed(
    out, tmp_path, capsys
):
    (out / "panda_task.csv").write_bytes(SECRET)
    assert main(["panda", "--out", str(out), "--space", "task"]) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "panda_task.csv").read_bytes() == SECRET
    os.remove(out / "panda_task.csv")
    victim = tmp_path / "victim.md"
    victim.write_bytes(SECRET)
    (out / "panda_task.md").symlink_to(victim)
    assert main(["panda", "--out", str(out), "--space", "task"]) == 2
    assert victim.read_bytes() == SECRET


def test_help_names_the_command(capsys):
    assert main(["--help"]) == 0
    assert "panda" in capsys.readouterr().out
    assert main(["panda", "--help"]) == 0
    text = capsys.readouterr().out
    assert "--t-final" in text and "--space {joint,task}" in text
