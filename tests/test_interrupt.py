"""Ctrl-C stops a parallel test run (pytest-xdist, as the configuration runs).

A terminal's Ctrl-C sends SIGINT to the whole foreground process group: the
pytest controller and its workers. The run below is a child pytest in a
session of its own, with the project's parallel options on one test that
sleeps; once the test has started, SIGINT goes to the child's group, and the
run must end, with a failing status, and take its workers with it.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

SLEEPER = """
import os, time

def test_sleeps(tmp_path_factory):
    with open(os.environ["SLEEPER_STARTED"], "w") as f:
        f.write(str(os.getpid()))
    time.sleep(600)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.skipif(sys.platform == "win32", reason="process groups are POSIX")
def test_ctrl_c_stops_an_xdist_run(tmp_path):
    (tmp_path / "test_sleeper.py").write_text(SLEEPER)
    (tmp_path / "pytest.ini").write_text(
        "[pytest]\naddopts = -n 2 --dist worksteal -p no:cacheprovider\n"
    )
    started = tmp_path / "started"
    env = dict(os.environ, SLEEPER_STARTED=str(started))
    proc = subprocess.Popen(
        [sys.executable, "-m", "pytest", "-q", str(tmp_path / "test_sleeper.py")],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        for _ in range(2400):  # the workers start within two minutes
            if (started.exists() and started.read_text()) or proc.poll() is not None:
                break
            time.sleep(0.05)
        assert started.exists(), proc.communicate(timeout=60)[0]
        worker = int(started.read_text())
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode not in (0, 5), out
    assert "KeyboardInterrupt" in out or "Interrupted" in out, out
    for _ in range(200):  # the worker is reaped soon after the controller
        if not _alive(worker):
            break
        time.sleep(0.05)
    assert not _alive(worker), f"worker {worker} survived the Ctrl-C"
