"""Files zdcontrol writes: never through a link, nothing of the user's replaced.

Links, foreign files, FIFOs and changed files are planted under the names
that ``zdcontrol reproduce``, ``zdcontrol compare``, :func:`zdcontrol.compare`
and :func:`zdcontrol.export_c` write, and the directories are made writable
by others. Each writer refuses with a typed error that names the file and
the flag, before anything is simulated, and the planted target is never
touched; with ``overwrite=True`` (``--force``) the name is replaced itself
(a link by a file), and still nothing is written through it.
"""

import json
import os
import stat
from pathlib import Path

import pytest

import zdcontrol as zd
from zdcontrol import OutputError, OutputExistsError, UnsafeDirectoryError
from zdcontrol.analysis import study
from zdcontrol.base import files
from zdcontrol.base.files import MANIFEST, OutputDirectory
from zdcontrol.cli import main
from zdcontrol.digital import export_c
from zdcontrol.paper import comparison, reproduce, run_comparison
from zdcontrol.paper.output import prepare_out
from zdcontrol.paper.reproduce import output_files
from zdcontrol.paper.runner import FIGURE_RUNS

PLANT = zd.plants.flexible_joint()
CTRL = zd.zd_controller(PLANT, 10)
SECRET = b"the user's precious data\n"


def _reproduce(out, **kw):
    return reproduce(out, figures=[3], quick=True, **kw)


def _compare(out, **kw):
    scenario = zd.Scenario("sine", "sin(t)", t_final=0.2)
    directory = OutputDirectory(out, **kw) if kw else out
    return zd.compare(
        {"ZD": CTRL}, [scenario], PLANT, samples_per_second=20, plot_dir=directory
    )


def _export(out, **kw):
    return export_c(CTRL, out, name="zd", **kw)


#: writer -> (call, a file it writes, the flag its messages name)
WRITERS = {
    "reproduce": (_reproduce, "report.md", "overwrite=True"),
    "reproduce-png": (_reproduce, "figure3.png", "overwrite=True"),
    "run_comparison": (
        lambda out, **kw: run_comparison(out, quick=True, **kw),
        "comparison.md",
        "overwrite=True",
    ),
    "compare-plot": (_compare, "sine.png", "overwrite=True"),
    "export_c-source": (_export, "zd.c", "overwrite=True"),
    "export_c-h": (_export, "zd.h", "overwrite=True"),
}


@pytest.fixture
def victim(tmp_path):
    target = tmp_path / "elsewhere" / "victim.txt"
    target.parent.mkdir()
    target.write_bytes(SECRET)
    return target


@pytest.fixture
def out(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


def _plant(kind: str, path: Path, victim: Path) -> None:
    if kind == "link":
        path.symlink_to(victim)
    elif kind == "dangling-link":  # writing through it would create the target
        path.symlink_to(victim.parent / "created-through-the-link")
    elif kind == "hard-link":
        os.link(victim, path)
    elif kind == "foreign-file":
        path.write_bytes(SECRET)
    elif kind == "fifo":  # opening it for reading would block
        os.mkfifo(path)
    elif kind == "changed":  # zdcontrol wrote it, the user edited it since
        OutputDirectory(path.parent).write_bytes(path.name, b"zdcontrol's")
        path.write_bytes(SECRET)
    else:  # pragma: no cover
        raise AssertionError(kind)


KINDS = ["link", "dangling-link", "hard-link", "foreign-file", "fifo", "changed"]


def _untouched(victim: Path) -> None:
    assert victim.read_bytes() == SECRET
    assert sorted(p.name for p in victim.parent.iterdir()) == ["victim.txt"]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("writer", list(WRITERS))
def test_a_planted_name_is_refused_before_anything_runs(
    writer, kind, out, victim, monkeypatch
):
    call, name, flag = WRITERS[writer]
    _plant(kind, out / name, victim)
    before = os.lstat(out / name)
    _forbid_runs(monkeypatch)
    with pytest.raises(OutputExistsError) as info:
        call(out)
    message = str(info.value)
    assert name in message and flag in message
    assert os.lstat(out / name).st_ino == before.st_ino  # left as it was
    _untouched(victim)


def _no_run(*args, **kwargs):  # pragma: no cover - fails the test if reached
    raise AssertionError("a simulation ran before the output was checked")


def _forbid_runs(monkeypatch) -> None:
    """Make every writer's first run fail the test: refusals come first."""
    for key in FIGURE_RUNS:
        monkeypatch.setitem(FIGURE_RUNS, key, _no_run)
    monkeypatch.setattr(comparison, "compare", _no_run)
    monkeypatch.setattr(study, "_run", _no_run)


@pytest.mark.parametrize("command", [["reproduce", "--figures", "3"], ["compare"]])
@pytest.mark.parametrize("kind", ["link", "foreign-file"])
def test_the_cli_refuses_with_status_2_naming_the_file_and_force(
    command, kind, out, victim, capsys
):
    name = "report.md" if command[0] == "reproduce" else "comparison.csv"
    _plant(kind, out / name, victim)
    assert main([*command, "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{out / name}" in err and "--force" in err
    _untouched(victim)


OVERWRITES = [("export_c-source", k) for k in KINDS] + [
    ("export_c-h", "link"),
    ("compare-plot", "link"),
    ("compare-plot", "foreign-file"),
]


@pytest.mark.parametrize("writer, kind", OVERWRITES)
def test_overwrite_replaces_the_name_never_what_it_points_to(writer, kind, out, victim):
    call, name, _ = WRITERS[writer]
    _plant(kind, out / name, victim)
    call(out, overwrite=True)
    info = os.lstat(out / name)
    assert stat.S_ISREG(info.st_mode) and info.st_nlink == 1
    assert (out / name).read_bytes() != SECRET
    _untouched(victim)
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert name in listed


def test_reproduce_with_force_replaces_a_link(out, victim):
    _plant("link", out / "figure3.png", victim)
    assert (
        main(["reproduce", "--quick", "--figures", "3", "--out", str(out), "--force"])
        == 0
    )
    assert (out / "figure3.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "figure3.png").is_symlink()
    _untouched(victim)
    # a second run may replace every file of the first without --force
    prepare_out(out, output_files([3]))


def test_zdcontrol_replaces_its_own_files(out):
    first = _export(out)
    second = _export(out)
    assert first == second
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert set(listed) == {"zd.c", "zd.h"}
    _compare(out)
    OutputDirectory(out).check(["sine.png", "zd.c", "zd.h"])  # a second run may
    assert set(json.loads((out / MANIFEST).read_text())["files"]) == {
        "zd.c",
        "zd.h",
        "sine.png",
    }


def test_export_c_writes_neither_file_when_one_is_in_the_way(out):
    (out / "zd.h").write_bytes(SECRET)
    with pytest.raises(OutputExistsError, match=r"zd\.h"):
        _export(out)
    assert sorted(p.name for p in out.iterdir()) == ["zd.h"]


def test_a_directory_in_the_way_is_refused_even_with_overwrite(out):
    (out / "zd.c").mkdir()
    for overwrite in (False, True):
        with pytest.raises(OutputExistsError, match="is a directory"):
            _export(out, overwrite=overwrite)


# -- directories others can write into -------------------------------------------


@pytest.mark.parametrize(
    "writer", ["reproduce", "run_comparison", "compare-plot", "export_c-source"]
)
def test_a_directory_writable_by_others_is_refused(writer, out, monkeypatch):
    _forbid_runs(monkeypatch)
    out.chmod(0o777)
    with pytest.raises(UnsafeDirectoryError) as info:
        WRITERS[writer][0](out)
    assert "writable by others (mode 777)" in str(info.value)
    assert "chmod +t" in str(info.value)
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("command", [["reproduce"], ["compare"]])
def test_the_cli_refuses_a_directory_writable_by_others(command, out, capsys):
    out.chmod(0o777)
    assert main([*command, "--quick", "--out", str(out)]) == 2
    assert "writable by others" in capsys.readouterr().err


def test_a_sticky_directory_is_accepted_only_when_it_is_yours(out, monkeypatch):
    out.chmod(0o1777)
    _export(out)  # sticky and owned by the user: others cannot replace its files
    me = os.getuid()
    monkeypatch.setattr(os, "getuid", lambda: me + 1)
    with pytest.raises(UnsafeDirectoryError, match=f"owned by uid {me}"):
        _export(out)


@pytest.mark.parametrize("below", ["", "results"])
@pytest.mark.parametrize("mode", [0o777, 0o1777])
def test_a_link_planted_in_a_shared_directory_is_refused(
    tmp_path, below, mode, monkeypatch
):
    shared, mine = tmp_path / "shared", tmp_path / "mine"
    shared.mkdir()
    mine.mkdir()
    (shared / "link").symlink_to(mine)
    shared.chmod(mode)
    target = shared / "link" / below if below else shared / "link"
    if mode & stat.S_ISVTX:  # a /tmp: the user's own link there is trusted
        assert OutputDirectory(target).path == target
        me = os.getuid()  # ... someone else's is not
        monkeypatch.setattr(os, "getuid", lambda: me + 1)
    _forbid_runs(monkeypatch)
    with pytest.raises(UnsafeDirectoryError, match="link' is a symbolic link"):
        _reproduce(target)
    assert list((mine / below).iterdir() if below else mine.iterdir()) == []


def test_created_directories_are_not_writable_by_others(tmp_path):
    old = os.umask(0)
    try:
        folder = OutputDirectory(tmp_path / "a" / "b").path
    finally:
        os.umask(old)
    for path in (folder, folder.parent):
        assert not path.stat().st_mode & stat.S_IWOTH


# -- the manifest ----------------------------------------------------------------


def _manifest(out: Path, kind: str, monkeypatch) -> None:
    _export(out)
    path = out / MANIFEST
    if kind == "garbage":
        path.write_text("{not json")
    elif kind == "wrong-format":
        path.write_text(json.dumps({"format": 99, "files": {}}))
    elif kind == "link":
        real = out.parent / "manifest-elsewhere.json"
        path.rename(real)
        path.symlink_to(real)
    elif kind == "not-mine":
        me = os.getuid()
        monkeypatch.setattr(os, "getuid", lambda: me + 1)
        out.chmod(0o755)


@pytest.mark.parametrize("kind", ["garbage", "wrong-format", "link", "not-mine"])
def test_a_manifest_zdcontrol_cannot_trust_is_refused(kind, out, monkeypatch):
    _manifest(out, kind, monkeypatch)
    with pytest.raises(OutputExistsError) as info:
        _export(out)
    assert MANIFEST in str(info.value) and "overwrite=True" in str(info.value)
    _export(out, overwrite=True)  # replaced
    if kind != "not-mine":  # (the patched uid makes every manifest foreign)
        _export(out)  # and trusted again


def test_a_forged_manifest_entry_does_not_free_a_file(out):
    (out / "zd.c").write_bytes(SECRET)
    forged = {"format": 1, "files": {"zd.c": "0" * 64, "zd.h": "0" * 64}}
    (out / MANIFEST).write_text(json.dumps(forged))
    with pytest.raises(OutputExistsError, match="changed since"):
        _export(out)
    assert (out / "zd.c").read_bytes() == SECRET


# -- the write itself --------------------------------------------------------------


def test_the_final_name_is_never_opened_even_if_a_check_is_raced(
    out, victim, monkeypatch
):
    # a link planted after the checks (a race): the write replaces the link
    directory = OutputDirectory(out)
    monkeypatch.setattr(OutputDirectory, "_obstacle", lambda *a: None)
    _plant("link", out / "zd.c", victim)
    directory.write_text("zd.c", "int x;\n")
    assert not (out / "zd.c").is_symlink()
    assert (out / "zd.c").read_text() == "int x;\n"
    _untouched(victim)


def test_a_failed_write_leaves_no_temporary_file(out, monkeypatch):
    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(OutputError, match="No space left on device"):
        OutputDirectory(out).write_text("zd.c", "int x;\n")
    monkeypatch.undo()
    assert list(out.iterdir()) == []


BAD_NAMES = [
    "../escape.png",
    "a/b.png",
    "..",
    ".hidden",
    "",
    "a\nb",
    "a\u2028b",
    "nul\0",
    "x" * 201,
    "back\\slash",
]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_only_plain_file_names(out, name):
    with pytest.raises(zd.ArgumentError, match="cannot write a file named"):
        OutputDirectory(out).write_text(name, "x")
    assert list(out.iterdir()) == []


def test_a_plot_prefix_cannot_leave_the_directory(out, tmp_path):
    scenario = zd.Scenario("sine", "sin(t)", t_final=0.2)
    with pytest.raises(zd.ArgumentError, match="cannot write a file named"):
        zd.compare({"ZD": CTRL}, [scenario], PLANT, plot_dir=out, plot_prefix="../")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


BAD_DIRECTORIES = [
    ("missing", lambda t: export_c(CTRL, t / "nope"), OutputError, "does not exist"),
    ("a-file", lambda t: export_c(CTRL, _file(t)), OutputError, "not a directory"),
    (
        "under-a-file",
        lambda t: reproduce(_file(t) / "sub", [3], True),
        OutputError,
        "cannot be created",
    ),
    ("empty", lambda t: reproduce("", [3], True), zd.ArgumentError, "not a usable"),
    ("nul", lambda t: export_c(CTRL, "a\0b"), zd.ArgumentError, "not a usable"),
    ("type", lambda t: OutputDirectory(3), zd.ArgumentTypeError, "must be a path"),
    (
        "overwrite-type",
        lambda t: OutputDirectory(t, overwrite="yes"),
        zd.ArgumentTypeError,
        "overwrite must be True or False",
    ),
    (
        "overwrite-twice",
        lambda t: reproduce(OutputDirectory(t), [3], overwrite=True),
        zd.ArgumentError,
        "create the OutputDirectory with overwrite=True",
    ),
]


def _file(tmp_path: Path) -> Path:
    path = tmp_path / "a-file"
    path.write_text("")
    return path


@pytest.mark.parametrize(
    "call, cls, fragment",
    [c[1:] for c in BAD_DIRECTORIES],
    ids=[c[0] for c in BAD_DIRECTORIES],
)
def test_bad_directories(tmp_path, call, cls, fragment):
    with pytest.raises(cls) as info:
        call(tmp_path)
    assert isinstance(info.value, zd.ZDControlError)
    assert fragment in str(info.value)
