"""The compiled-code cache: per-user, verified, self-repairing, keyed by content.

Expected trajectories come from python-control (``backend="control"``) or
from the closed form x(t) = x0 exp(-a t) of x' = -a x.
"""

import glob
import os
import stat
import warnings

import control as ct
import numba
import numpy as np
import pytest
import sympy as sp

import zdcontrol as zd
from zdcontrol.sim import loader

T = np.linspace(0, 1, 11)


def decay_loop(a: float = 2.0, name: str = "decay", param: str = "a"):
    """x' = -a x (a a parameter), y = x: x(t) = x0 exp(-a t)."""
    x, u, k = sp.symbols(f"x u {param}")
    blk = zd.SymbolicIOSystem(
        states=[x],
        inputs=[u],
        dynamics=[-k * x + u],
        outputs=[x],
        params={k: a},
        output_names=["y"],
        name="p",
    )
    zero = ct.ss([], [], [], [[0.0]], inputs="y", outputs="u", name="k")
    return ct.interconnect(
        [blk, zero],
        connections=[["k.y", "p.y"], ["p.u", "k.u"]],
        outlist=["p.y"],
        outputs=["y"],
        name=name,
        check_unused=False,
    )


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache directory and an empty in-process cache."""
    path = tmp_path / "cache"
    monkeypatch.setenv("ZDCONTROL_CACHE_DIR", str(path))
    monkeypatch.setattr(loader, "_LOADED", {})
    monkeypatch.setattr(loader, "_WARNED", set())
    return path


def entry(path) -> str:
    (name,) = [n for n in os.listdir(path) if n.endswith(".py")]
    return os.path.join(path, name)


def run(a: float = 2.0, name: str = "decay"):
    resp = zd.simulate(decay_loop(a, name), T, X0=[1.0], backend="numba")
    np.testing.assert_allclose(resp.states.reshape(-1), np.exp(-a * T), rtol=1e-6)
    return resp


def test_cache_dir_is_private(cache):
    run()
    assert stat.S_IMODE(os.stat(cache).st_mode) == 0o700
    with open(entry(cache), encoding="utf-8") as fh:
        assert "def rhs" in fh.read()


def test_default_dir_is_per_user_never_tmp(monkeypatch, tmp_path):
    monkeypatch.delenv("ZDCONTROL_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert loader.cache_dir() == str(tmp_path / "xdg" / "zdcontrol")


@pytest.mark.skipif(os.name == "nt", reason="POSIX permissions")
def test_group_writable_dir_is_refused(cache):
    cache.mkdir(mode=0o700)
    os.chmod(cache, 0o777)
    with pytest.warns(zd.CacheWarning, match="writable by group or others"):
        assert load() == [42.0]
    assert os.listdir(cache) == []


@pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX owners")
def test_dir_of_another_user_is_refused(cache, monkeypatch):
    cache.mkdir(mode=0o700)
    monkeypatch.setattr(os, "getuid", lambda: os.stat(cache).st_uid + 1)
    with pytest.warns(zd.CacheWarning, match="owned by another user"):
        assert load() == [42.0]
    assert os.listdir(cache) == []


# A generated module in miniature: the loader checks and loads it like a
# loop's (numba compiles its functions only when they are first called; the
# test calls ``seen``, which stays plain Python).
SOURCE = """
import math

import numpy as np


def _interp(t, T, row):
    return 0.0


def rhs(t, x, p, T, U, out):
    out[0] = -x[0]
    return 0


jac = outputs = guards = rhs


def seen(t, x, p, T, U, s):
    s[0] = 42.0
    return 0
"""


def load():
    s = np.zeros(1)
    loader.load(SOURCE, jit=True)["seen"](0.0, None, None, None, None, s)
    return s.tolist()


def test_unwritable_cache_compiles_in_memory_with_one_warning(cache, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    os.environ["ZDCONTROL_CACHE_DIR"] = str(blocker / "cache")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert load() == [42.0]
        loader._LOADED.clear()
        assert load() == [42.0]
    cache_warnings = [w for w in caught if issubclass(w.category, zd.CacheWarning)]
    assert len(cache_warnings) == 1
    assert "compiling in memory" in str(cache_warnings[0].message)


def test_tampered_entry_never_runs(cache, tmp_path):
    assert load() == [42.0]
    path = entry(cache)
    marker = tmp_path / "PWNED"
    evil = (
        f"open({str(marker)!r}, 'w').write('x')\n"
        "def seen(t, x, p, T, U, s):\n    s[0] = 666.0\n    return 0\n"
        "rhs = jac = outputs = guards = _interp = seen\n"
    )
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(evil)
    loader._LOADED.clear()  # as in a new process
    assert load() == [42.0]
    assert not marker.exists()
    with open(path, encoding="utf-8") as fh:
        assert fh.read() == SOURCE


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage", "directory"])
def test_corrupt_entry_is_rebuilt(cache, damage):
    assert load() == [42.0]
    path = entry(cache)
    if damage == "directory":
        os.remove(path)
        os.mkdir(path)
        (cache / os.path.basename(path) / "inner").write_text("x")
    else:
        text = {"truncate": SOURCE[:40], "empty": "", "garbage": "\x00!@#"}[damage]
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    loader._LOADED.clear()
    assert load() == [42.0]
    with open(path, encoding="utf-8") as fh:
        assert fh.read() == SOURCE


# -- stale loops: the cache is keyed by content ------------------------------


def agree(loop, **kw):
    new = zd.simulate(loop, T, backend="python", **kw)
    ref = zd.simulate(loop, T, backend="control", **kw)
    np.testing.assert_allclose(new.outputs, ref.outputs, rtol=1e-6, atol=1e-9)
    return new


def test_changed_loop_params_recompile():
    loop = decay_loop(2.0)
    first = agree(loop, X0=[1.0])
    loop.params = {"a": 5.0}
    second = agree(loop, X0=[1.0])
    np.testing.assert_allclose(second.outputs.reshape(-1), np.exp(-5.0 * T), rtol=1e-6)
    assert not np.allclose(first.outputs, second.outputs)


def test_changed_block_params_follow_python_control():
    # python-control passes the loop's params (merged from the blocks' when
    # the loop was built) down to the blocks: they win over a block's own
    # changed value, on both backends.
    loop = decay_loop(2.0)
    agree(loop, X0=[1.0])
    loop.syslist[0].params["a"] = 4.0
    resp = agree(loop, X0=[1.0])
    np.testing.assert_allclose(resp.outputs.reshape(-1), np.exp(-2.0 * T), rtol=1e-6)
    del loop.params["a"]
    resp = agree(loop, X0=[1.0])
    np.testing.assert_allclose(resp.outputs.reshape(-1), np.exp(-4.0 * T), rtol=1e-6)


def test_changed_matrix_recompiles():
    loop = decay_loop(2.0)
    agree(loop, X0=[1.0])
    # the feedback gain k: u = -3 y, so x' = -(2 + 3) x
    loop.syslist[1].D[0, 0] = -3.0
    resp = agree(loop, X0=[1.0])
    np.testing.assert_allclose(resp.outputs.reshape(-1), np.exp(-5.0 * T), rtol=1e-6)


def test_swapped_block_recompiles():
    loop = decay_loop(2.0)
    agree(loop, X0=[1.0])
    # (a block with its own parameter name: the loop's params hold only "a")
    loop.syslist[0] = decay_loop(7.0, param="b").syslist[0]
    resp = agree(loop, X0=[1.0])
    np.testing.assert_allclose(resp.outputs.reshape(-1), np.exp(-7.0 * T), rtol=1e-6)


def test_changed_expressions_recompile():
    loop = decay_loop(2.0)
    agree(loop, X0=[1.0])
    block = loop.syslist[0]
    x, u = block.sym_states[0], block.sym_inputs[0]
    block.sym_dynamics = (-x / 2 + u,)
    block._build_functions()
    resp = agree(loop, X0=[1.0])
    np.testing.assert_allclose(resp.outputs.reshape(-1), np.exp(-0.5 * T), rtol=1e-6)


def test_unchanged_loop_hits_the_cache():
    loop = decay_loop(2.0)
    first = zd.compile_loop(loop, backend="python")
    assert zd.compile_loop(loop, backend="python") is first
    # the cache is keyed by content: an equal loop shares the compiled one
    assert zd.compile_loop(decay_loop(2.0), backend="python") is first
    loop.params = {"a": 3.0}
    assert zd.compile_loop(loop, backend="python") is not first


# -- numba's own entries: damaged, unwritable, or sent elsewhere -------------


def fresh(monkeypatch):
    """Forget every loaded module and compiled loop of this process."""
    from zdcontrol.sim import cache as compiled_cache

    monkeypatch.setattr(loader, "_LOADED", {})
    monkeypatch.setattr(compiled_cache, "_CACHE", type(compiled_cache._CACHE)())


@pytest.mark.parametrize("suffix", [".nbi", ".nbc"])
def test_damaged_numba_entry_is_rebuilt_with_one_warning(cache, monkeypatch, suffix):
    run(name=f"damaged{suffix[1:]}")
    entries = glob.glob(str(cache / "__pycache__" / f"*{suffix}"))
    assert entries
    for path in entries:
        with open(path, "wb") as fh:
            fh.write(b"\x80\x04not a pickle")
    fresh(monkeypatch)
    with pytest.warns(zd.CacheWarning, match="could not be loaded"):
        run(name=f"damaged{suffix[1:]}")
    fresh(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("error", zd.CacheWarning)
        run(name=f"damaged{suffix[1:]}")  # rebuilt: loads without a warning


def test_numba_cache_dir_is_never_used_for_zdcontrols_kernels(cache, tmp_path):
    # NUMBA_CACHE_DIR (numba's config) points elsewhere: zdcontrol's machine
    # code and the index files numba unpickles stay in the verified directory

    elsewhere = tmp_path / "numba-cache"
    elsewhere.mkdir()
    config = numba.core.config
    saved = config.CACHE_DIR
    config.CACHE_DIR = str(elsewhere)
    try:
        run(name="elsewhere")
    finally:
        config.CACHE_DIR = saved
    assert not any(elsewhere.rglob("*"))
    assert glob.glob(str(cache / "__pycache__" / "*.nbi"))
    assert config.CACHE_DIR == saved


@pytest.mark.parametrize("where", ["pycache", "everywhere"])
def test_read_only_numba_cache_warns_and_compiles_in_memory(cache, monkeypatch, where):
    # numba's __pycache__ read-only (numba falls back to another directory)
    # or no writable directory at all (numba raises RuntimeError "cannot
    # cache function"): one CacheWarning, the numbers of x' = -a x
    (cache / "__pycache__").mkdir(parents=True, mode=0o700)
    fresh(monkeypatch)
    write = loader._write_verified
    blocked = {"path": str(cache / "__pycache__") if where == "pycache" else "/"}

    def write_source(path, source):  # zdcontrol's own .py entry is writable
        saved, blocked["path"] = blocked["path"], str(cache / "__pycache__")
        try:
            return write(path, source)
        finally:
            blocked["path"] = saved

    monkeypatch.setattr(loader, "_write_verified", write_source)
    import builtins

    real_os_open, real_open = os.open, builtins.open

    def os_open(path, flags, *args, **kwargs):
        if _under(path, blocked["path"]) and flags & (
            os.O_CREAT | os.O_WRONLY | os.O_RDWR
        ):
            raise PermissionError(13, "Permission denied", str(path))
        return real_os_open(path, flags, *args, **kwargs)

    def open_(file, mode="r", *args, **kwargs):
        if _under(file, blocked["path"]) and any(c in mode for c in "wax+"):
            raise PermissionError(13, "Permission denied", str(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(os, "open", os_open)
    monkeypatch.setattr(builtins, "open", open_)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run(a=3.25, name=f"readonly_{where}")
    messages = [str(w.message) for w in caught if w.category is zd.CacheWarning]
    assert len(messages) == 1, messages
    assert "numba cannot write its cache" in messages[0]
    assert "compiling in memory" in messages[0] and "ZDCONTROL_CACHE_DIR" in messages[0]
    assert not glob.glob(str(cache / "__pycache__" / "*.nbi"))


def _under(path, directory: str) -> bool:
    try:
        return os.path.abspath(os.fspath(path)).startswith(os.path.abspath(directory))
    except TypeError:
        return False


def test_a_cache_that_cannot_be_saved_warns_once_and_runs(cache, monkeypatch):
    # the directory is writable when numba's dispatcher is made and no longer
    # when numba saves the machine code after compiling: the compiled code
    # runs, with one CacheWarning (numba raised PermissionError)
    directory = loader.cache_dir()
    assert loader._numba_cache(directory)
    path = os.path.join(directory, "zd_save_probe.py")
    source = "def twice(x):\n    return 2.0 * x\n"
    with open(path, "w") as fh:
        fh.write(source)
    namespace = {"__name__": "zd_save_probe", "__file__": path}
    exec(compile(source, path, "exec"), namespace)
    twice = loader._jit(numba, True, directory)(namespace["twice"])
    pycache = cache / "__pycache__"
    os.chmod(pycache, 0o500)  # read-only (a user other than root is refused)

    def refuse(self, *args, **kwargs):  # and as root, where the mode is no bar
        raise PermissionError(13, "Permission denied", str(pycache))

    monkeypatch.setattr(numba.core.caching.IndexDataCacheFile, "save", refuse)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert twice(1.5) == 3.0
            assert twice(2) == 4.0  # a second compilation, no second warning
    finally:
        os.chmod(pycache, 0o700)
    messages = [str(w.message) for w in caught if w.category is zd.CacheWarning]
    assert len(messages) == 1, messages
    assert f"numba cannot save its cache in {str(pycache)!r}" in messages[0]
    assert "Permission denied" in messages[0] and "ZDCONTROL_CACHE_DIR" in messages[0]
    assert not glob.glob(str(pycache / "*.nbi"))
