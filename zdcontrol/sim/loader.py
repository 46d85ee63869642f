r"""Loading a loop's generated module: in memory, or through a verified per-user cache.

:func:`load` executes the generated source of a loop
(:mod:`zdcontrol.sim.codegen`) as a module, binds the integrators to it
(:func:`zdcontrol.sim.kernels.interface.bind`) and, for the ``"numba"``
backend, compiles its functions with numba (lazily, at their first call).
Plain Python code (the ``"python"`` backend) never touches the disk.

numba keeps machine code in a file cache next to a module's source, so the
source of a numba module is written to the cache directory, which is per
user: ``$ZDCONTROL_CACHE_DIR`` when set, else the platform's user cache
directory (``$XDG_CACHE_HOME/zdcontrol`` or ``~/.cache/zdcontrol`` on Linux,
``~/Library/Caches/zdcontrol`` on macOS, ``%LOCALAPPDATA%\zdcontrol`` on
Windows). It is created with mode 0700, and refused (with one
:class:`~zdcontrol.CacheWarning`, the code is then compiled in memory) when
it is owned by another user, writable by group or others, or cannot be
written. There is no shared fallback: numba's own cache of zdcontrol's
functions is kept in that directory's ``__pycache__`` (checked the same
way) whatever ``NUMBA_CACHE_DIR`` says, and compiled in memory when it
cannot be.

The file on disk is never what runs: the module is executed from the source
generated in this process (the file only tells numba where to keep its
cache), and the file is rewritten when its content differs from that source
(a truncated, empty, tampered or foreign entry, or a directory in its
place). numba's cache entries are read by numba; an entry that fails to
load (damaged) is removed and the function compiled again, and an entry that
cannot be saved after a compilation (the directory became read-only) is
skipped, each with one :class:`~zdcontrol.CacheWarning`.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import os
import shutil
import stat
import sys
import threading
import types
import warnings
from collections.abc import Callable

from ..exceptions import CacheWarning
from .kernels import interface

__all__ = ["cache_dir", "load", "numba_cached"]

#: The generated functions compiled by numba (``seen`` serves error messages
#: from Python only).
_JITTED = ("_interp", "rhs", "jac", "outputs", "guards")


_LOADED: dict[tuple, dict] = {}


_WARNED: set[str] = set()


_LOCK = threading.RLock()


def _default_root() -> str:
    if sys.platform == "darwin":
        return os.path.join(os.path.expanduser("~/Library/Caches"), "zdcontrol")
    if os.name == "nt":
        base = os.environ.get("LOCALAPPDATA") or os.path.expanduser("~\\AppData\\Local")
        return os.path.join(base, "zdcontrol")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache")
    return os.path.join(base, "zdcontrol")


def _warn_once(message: str) -> None:
    if message not in _WARNED:
        _WARNED.add(message)
        warnings.warn(message, CacheWarning, stacklevel=4)


def _unsafe(path: str) -> str | None:
    """Why a cache directory must not be used, or None when it is safe."""
    info = os.lstat(path)
    if stat.S_ISLNK(info.st_mode):
        return "is a symbolic link (it could point anywhere)"
    if not stat.S_ISDIR(info.st_mode):
        return "is not a directory"
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        return f"is owned by another user (uid {info.st_uid})"
    if os.name != "nt" and info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"is writable by group or others (mode {stat.S_IMODE(info.st_mode):o})"
    if not os.access(path, os.W_OK | os.X_OK):
        return "is not writable"
    return None


def _private_dir(path: str) -> str | None:
    """Create ``path`` (mode 0700) if needed; why it is unsafe, or None."""
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
        return _unsafe(path)
    except OSError as exc:
        return f"cannot be created ({exc.strerror or exc})"


def cache_dir() -> str | None:
    """The per-user cache directory for numba code, or None (in memory).

    Returns
    -------
    str or None
        The directory (created with mode 0700 if needed); None, after one
        :class:`~zdcontrol.CacheWarning`, when it cannot be used safely.

    Examples
    --------
    >>> import os, tempfile
    >>> root = tempfile.mkdtemp()
    >>> os.environ["ZDCONTROL_CACHE_DIR"] = os.path.join(root, "cache")
    >>> path = cache_dir()
    >>> oct(os.stat(path).st_mode & 0o777)
    '0o700'
    >>> del os.environ["ZDCONTROL_CACHE_DIR"]
    """
    root = os.environ.get("ZDCONTROL_CACHE_DIR") or _default_root()
    reason = _private_dir(root)
    if reason is None:
        return root
    _warn_once(
        f"the zdcontrol cache directory {root!r} {reason}; compiling in memory "
        "(numba then recompiles in every process). Set ZDCONTROL_CACHE_DIR to a "
        "directory of your own (mode 0700) to keep compiled code between runs."
    )
    return None


def _write_verified(path: str, source: str) -> bool:
    """Make ``path`` hold exactly ``source``; False if that is impossible."""
    data = source.encode("utf-8")
    try:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        elif os.path.lexists(path):
            if os.path.islink(path):
                os.remove(path)
            else:
                with open(path, "rb") as fh:
                    if fh.read() == data:
                        return True
        tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except OSError as exc:
        _warn_once(
            f"cannot write the zdcontrol cache entry {path!r} ({exc}); compiling "
            "in memory"
        )
        return False
    return True


def _numba_cache(directory: str) -> bool:
    """Whether numba may keep machine code in ``directory/__pycache__``."""
    pycache = os.path.join(directory, "__pycache__")
    reason = _private_dir(pycache)
    if reason is None:
        return True
    _warn_once(
        f"numba's cache directory {pycache!r} {reason}; compiling in memory "
        "(numba then recompiles in every process). Remove it, or set "
        "ZDCONTROL_CACHE_DIR to a directory of your own (mode 0700)."
    )
    return False


@contextlib.contextmanager
def _in_tree_cache(numba):
    """numba's cache locator chooses the module's own ``__pycache__``.

    ``NUMBA_CACHE_DIR`` (and a custom locator list) would send zdcontrol's
    machine code, and the index files numba unpickles, to a directory that
    is not verified; while the dispatchers are made they are set aside.
    """
    config = numba.core.config
    saved = {k: getattr(config, k, "") for k in ("CACHE_DIR", "CACHE_LOCATOR_CLASSES")}
    try:
        for key in saved:
            setattr(config, key, "")
        yield
    finally:
        for key, value in saved.items():
            setattr(config, key, value)


def _jit(numba, cache: bool, directory: str | None) -> Callable:
    """The decorator of zdcontrol's numba functions (cached in ``directory``)."""
    options = {"nogil": True, "error_model": "numpy"}

    def jit(fn):
        if not cache:
            return numba.njit(**options)(fn)
        with _in_tree_cache(numba):
            try:
                dispatcher = numba.njit(cache=True, **options)(fn)
            except RuntimeError as exc:  # no directory numba can write into
                if "cannot cache" not in str(exc):
                    raise
                dispatcher = None
        where = getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
        pycache = os.path.join(str(directory), "__pycache__")
        if isinstance(where, str) and os.path.dirname(where) == directory:
            _saving_warns(dispatcher._cache, pycache)
            return dispatcher
        _warn_once(
            f"numba cannot write its cache in {pycache!r} (read-only or full); "
            "compiling in memory (numba then recompiles in "
            "every process). Make it writable, or set ZDCONTROL_CACHE_DIR to a "
            "writable directory of your own (mode 0700)."
        )
        return numba.njit(**options)(fn)

    return jit


def _saving_warns(cache, pycache: str) -> None:
    """numba's cache ``cache`` warns instead of raising when it cannot save.

    The directory was writable when the dispatcher was made; it may not be
    when numba saves the machine code after a compilation (made read-only,
    full, removed): the compiled code is used all the same, with one
    :class:`~zdcontrol.CacheWarning`.
    """
    save = cache.save_overload

    def save_overload(sig, data):
        try:
            save(sig, data)
        except OSError as exc:
            _warn_once(
                f"numba cannot save its cache in {pycache!r} "
                f"({exc.strerror or exc}); the code compiled in this process is "
                "used, and compiled again in the next one. Make the directory "
                "writable, or set ZDCONTROL_CACHE_DIR to a writable directory of "
                "your own (mode 0700)."
            )

    cache.save_overload = save_overload


def _deferred_jacobian(namespace: dict, make: Callable[[], str], filename: str):
    """A ``jac`` that prints, compiles and runs the real one at its first call."""
    real: list = []

    def jac(t, x, p, T, U, out):
        if not real:
            with _LOCK:
                if not real:
                    code = compile(make(), filename, "exec")
                    exec(code, namespace)  # generated in this process, never read
                    real.append(namespace["jac"])
        return real[0](t, x, p, T, U, out)

    return jac


def _namespace(
    source: str, modname: str, jit: bool, jacobian: Callable[[], str] | None = None
) -> dict:
    """Execute the freshly generated ``source`` (never a file's content)."""
    path = None
    directory = cache_dir() if jit else None
    if directory is not None:
        candidate = os.path.join(directory, modname + ".py")
        if _write_verified(candidate, source):
            path = candidate
    module = types.ModuleType(modname)
    if path is not None:
        module.__file__ = path
        sys.modules[modname] = module
    filename = path or f"<zdcontrol {modname}>"
    code = compile(source, filename, "exec")
    namespace = vars(module)
    exec(code, namespace)  # the source generated in this process, not a file
    if "jac" not in namespace:
        if jit or jacobian is None:
            raise RuntimeError(f"{modname} has no Jacobian and none to generate")
        namespace["jac"] = _deferred_jacobian(namespace, jacobian, filename)
    decorator = None
    if jit:
        import numba

        cache = path is not None and directory is not None and _numba_cache(directory)
        decorator = _jit(numba, cache, directory)
        for name in _JITTED:
            namespace[name] = decorator(namespace[name])
    interface.bind(namespace, decorator, filename)
    namespace["_ZD_CACHED"] = decorator is not None and path is not None
    return namespace


def module_name(source: str) -> str:
    """The module name of a generated source (from its digest).

    Parameters
    ----------
    source : str
        The generated source.

    Returns
    -------
    str
        ``"_zdcontrol_loop_"`` and the first 24 hex digits of the source's
        SHA-256: equal sources share one module (and one numba cache entry).
    """
    return "_zdcontrol_loop_" + hashlib.sha256(source.encode("utf-8")).hexdigest()[:24]


def load(source: str, jit: bool, jacobian: Callable[[], str] | None = None) -> dict:
    """The namespace of a loop's generated module, its integrators bound.

    Parameters
    ----------
    source : str
        The generated source (:func:`zdcontrol.sim.codegen.generate`, with
        :func:`~zdcontrol.sim.codegen.jacobian` appended for numba).
    jit : bool
        Compile with numba (at the first call of each function).
    jacobian : callable, optional
        Plain Python only, for a ``source`` without ``jac``: returns the
        source of ``jac``, which is then generated and compiled at the first
        call of ``jac`` (explicit methods never pay for it).

    Returns
    -------
    dict
        The module's namespace: the generated functions (``rhs``, ``jac``,
        ``outputs``, ``guards``, ``seen``) and the integrators
        (``ode_rhs``, ``ode_jac``, ``sample_all``, ``run_adams``...); the same
        dict for the same source in one process.
    """
    key = (module_name(source), jit)
    with _LOCK:
        if key not in _LOADED:
            _LOADED[key] = _namespace(source, key[0], jit, jacobian)
        return _LOADED[key]


def forget(source: str) -> None:
    """Drop a module and numba's cache entries for it (a damaged entry).

    The next :func:`load` builds it again, and numba compiles it afresh.

    Parameters
    ----------
    source : str
        The generated source.
    """
    name = module_name(source)
    with _LOCK:
        _LOADED.pop((name, True), None)
        sys.modules.pop(name, None)
        root = os.environ.get("ZDCONTROL_CACHE_DIR") or _default_root()
        for entry in glob.glob(os.path.join(root, "__pycache__", name + ".*")):
            with contextlib.suppress(OSError):
                os.remove(entry)
    _warn_once(
        f"a numba cache entry of {name} in {root!r} could not be loaded (damaged); "
        "it was removed and the code compiled again"
    )


def numba_cached(source: str) -> bool:
    """Whether numba's machine code for ``source`` is in the disk cache.

    Parameters
    ----------
    source : str
        The complete generated module, Jacobian included (what
        :func:`load` compiles for numba).

    Returns
    -------
    bool
        True when this process already compiled it with numba, or numba's
        index files for it exist in :func:`cache_dir` (checked without
        warnings; any doubt gives False).
    """
    name = module_name(source)
    namespace = _LOADED.get((name, True))
    if namespace is not None and namespace["ode_rhs"].signatures:
        return True
    root = os.environ.get("ZDCONTROL_CACHE_DIR") or _default_root()
    try:
        names = os.listdir(os.path.join(root, "__pycache__"))
    except OSError:
        return False
    prefix = f"{name}.ode_rhs"
    return any(n.startswith(prefix) and n.endswith(".nbi") for n in names)
