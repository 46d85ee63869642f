"""Safe writes: no write through a link, nothing of the user's overwritten.

Every file zdcontrol writes (the results of ``zdcontrol reproduce`` and
``zdcontrol compare``, the plots of :func:`~zdcontrol.compare`, the C files
of :func:`~zdcontrol.export_c`) goes through :class:`OutputDirectory`:

- **The directory** must be a directory others cannot write into: a mode
  with ``o+w`` is refused (:class:`~zdcontrol.UnsafeDirectoryError`), unless
  the directory is sticky and owned by the user (a private ``/tmp``-like
  directory: others may add names there but cannot replace or remove the
  user's files). A group-writable directory is accepted: its group is
  trusted. Directories zdcontrol creates are never writable by others.
- **A file** is written to a fresh temporary name in the same directory,
  created exclusively (``O_CREAT | O_EXCL | O_NOFOLLOW``), then renamed over
  its name (``os.replace``, which replaces a link itself and never follows
  it): the final name is never opened for writing, and a reader never sees
  half a file.
- **The manifest** ``.zdcontrol-manifest.json``
  (:mod:`zdcontrol.base.manifest`) lists the files zdcontrol
  wrote in the directory with the SHA-256 of their content. A file already
  there is replaced only when the manifest lists it with its current content
  (zdcontrol wrote it and nobody changed it since); anything else in the way
  (a user's file, a changed file, a link, a FIFO) needs ``overwrite=True``
  (``--force`` on the command line) and raises
  :class:`~zdcontrol.OutputExistsError` naming the file and the flag. A
  directory in the way is always refused. The manifest is trusted only when
  it is a regular file owned by the user.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import secrets
import stat
from collections.abc import Iterable, Iterator
from pathlib import Path

from ..exceptions import (
    ArgumentError,
    ArgumentTypeError,
    OutputError,
    OutputExistsError,
    UnsafeDirectoryError,
)
from .manifest import (
    MANIFEST,
    MAX_MANIFEST_BYTES,
    digest,
    manifest_bytes,
    trusted,
)

__all__ = ["MANIFEST", "OutputDirectory", "figure_bytes", "output_directory"]

#: Longest file name accepted (the temporary name adds about 30 characters).
MAX_FILE_NAME = 200

_POSIX = os.name == "posix"
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
_DIRECTORY = getattr(os, "O_DIRECTORY", 0)
_DIR_FD = {os.open, os.stat, os.replace, os.unlink} <= os.supports_dir_fd


def _check_file_name(name) -> str:
    if not isinstance(name, str):
        raise ArgumentTypeError(f"a file name must be a str, got {type(name).__name__}")
    if (
        not name
        or len(name) > MAX_FILE_NAME
        or name.startswith(".")
        or not name.isprintable()
        or any(c in name for c in "/\\\0")
    ):
        raise ArgumentError(
            f"cannot write a file named {name[:80]!r}: a file name here is at most "
            f"{MAX_FILE_NAME} printable characters, without '/' or '\\' and not "
            "starting with '.' (kept for zdcontrol's manifest and temporary files); "
            "rename it (a scenario or controller name becomes part of a file name)"
        )
    return name


def _unsafe(info: os.stat_result) -> str | None:
    """Why a directory with this status is refused, or None."""
    if not _POSIX or not info.st_mode & stat.S_IWOTH:
        return None
    mode = f"mode {stat.S_IMODE(info.st_mode):o}"
    if not info.st_mode & stat.S_ISVTX:
        return f"is writable by others ({mode})"
    if info.st_uid != os.getuid():
        return f"is writable by others and owned by uid {info.st_uid} ({mode})"
    return None


def _planted_link(path: Path) -> str | None:
    """Which component of ``path`` is a link that others could have planted,
    or None: a link in a directory others can write into, unless the
    directory is sticky and the link the user's."""
    here = Path(os.path.abspath(path))
    for part in (here, *here.parents):
        if part == part.parent or not os.path.islink(part):
            continue
        parent = os.stat(part.parent)
        if not _POSIX or not parent.st_mode & stat.S_IWOTH:
            continue
        mine = os.lstat(part).st_uid == os.getuid()
        if not (parent.st_mode & stat.S_ISVTX and mine):
            mode = f"mode {stat.S_IMODE(parent.st_mode):o}"
            return (
                f"{str(part)!r} is a symbolic link in a directory others can "
                f"write into ({mode})"
            )
    return None


class OutputDirectory:
    """A directory zdcontrol writes its files into, safely.

    Parameters
    ----------
    path : str or os.PathLike
        The directory.
    create : bool, default True
        Create it (and its missing parents, never writable by others) when it
        does not exist; with False a missing directory is an error.
    overwrite : bool, default False
        Replace files that zdcontrol did not write (or that were changed
        since), and links, under the names it writes.
    override : str, default "overwrite=True"
        How the caller allows overwriting, for the messages (the command line
        says ``"--force"``).

    Raises
    ------
    ArgumentTypeError
        If ``path`` is not a path or ``create``/``overwrite`` not a bool.
    OutputError
        If the directory does not exist (``create=False``), cannot be
        created or opened, or is not a directory.
    UnsafeDirectoryError
        If others can write into it (see the module's description).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = OutputDirectory(os.path.join(tmp, "results"))
    ...     _ = out.write_text("notes.md", "first\\n")
    ...     _ = out.write_text("notes.md", "second\\n")  # zdcontrol's own file
    ...     with open(os.path.join(tmp, "results", "mine.txt"), "w") as fh:
    ...         _ = fh.write("the user's")
    ...     out.write_text("mine.txt", "zdcontrol's")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    zdcontrol.exceptions.OutputExistsError: '.../mine.txt' was not written by ...
    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        create: bool = True,
        overwrite: bool = False,
        override: str = "overwrite=True",
    ):
        if isinstance(path, OutputDirectory) or not isinstance(path, str | os.PathLike):
            raise ArgumentTypeError(
                f"the output directory must be a path, got {type(path).__name__}"
            )
        for label, flag in (("create", create), ("overwrite", overwrite)):
            if not isinstance(flag, bool):
                raise ArgumentTypeError(
                    f"{label} must be True or False, got {type(flag).__name__}"
                )
        if not isinstance(override, str):
            raise ArgumentTypeError("override must be a str")
        text = os.fsdecode(os.fspath(path))
        if not text or "\0" in text:
            raise ArgumentError(
                f"the output directory {text!r} is not a usable path (empty, or with "
                "a null character); give a directory"
            )
        self.path = Path(path)
        self.overwrite = overwrite
        self.override = override
        if create:
            self._make()
        with self._opened():
            pass

    def __repr__(self) -> str:
        return f"OutputDirectory({str(self.path)!r}, overwrite={self.overwrite})"

    # -- the directory ------------------------------------------------------
    def _fail(
        self, problem: str, exc: OSError | None = None, fix: str = ""
    ) -> OutputError:
        reason = f" ({exc.strerror or exc})" if exc is not None else ""
        return OutputError(
            f"cannot write into {str(self.path)!r}: {problem}{reason}; "
            f"{fix or 'choose another directory'}"
        )

    def _make(self) -> None:
        missing = []
        here = self.path
        while not os.path.lexists(here) and here != here.parent:
            missing.append(here)
            here = here.parent
        for folder in reversed(missing):
            try:
                os.mkdir(folder, 0o775)  # never writable by others, whatever the umask
            except FileExistsError:
                continue
            except OSError as exc:
                raise self._fail(f"{str(folder)!r} cannot be created", exc) from None

    @contextlib.contextmanager
    def _opened(self) -> Iterator[int | None]:
        """The directory's descriptor (None without dir_fd support), checked."""
        try:
            info = os.stat(self.path)
        except FileNotFoundError:
            raise self._fail(
                "it does not exist", fix="create it or choose another directory"
            ) from None
        except OSError as exc:
            raise self._fail("it cannot be read", exc) from None
        if not stat.S_ISDIR(info.st_mode):
            raise self._fail("it is not a directory")
        planted = _planted_link(self.path)
        if planted:
            raise UnsafeDirectoryError(
                f"refusing to write into {str(self.path)!r}: {planted}, so anyone "
                "could have planted it; give the directory's real path"
            )
        fd = None
        if _DIR_FD:
            try:
                fd = os.open(self.path, os.O_RDONLY | _DIRECTORY | _CLOEXEC)
            except OSError as exc:
                raise self._fail("it cannot be opened", exc) from None
        try:
            reason = _unsafe(os.fstat(fd) if fd is not None else info)
            if reason:
                raise UnsafeDirectoryError(
                    f"refusing to write into {str(self.path)!r}: it {reason}, so "
                    "anyone could plant files or links under the names zdcontrol "
                    "writes; choose a directory of your own (not writable by "
                    "others), or, if it is yours, make it sticky (chmod +t)"
                )
            yield fd
        finally:
            if fd is not None:
                os.close(fd)

    def _where(self, fd: int | None, name: str) -> tuple[str | Path, int | None]:
        """``(path, dir_fd)`` of ``name`` for the os functions."""
        return (name, fd) if fd is not None else (self.path / name, None)

    # -- the manifest -------------------------------------------------------
    def _read(self, fd: int | None, name: str, limit: int | None) -> tuple | None:
        """``(status, content)`` of a regular file, never through a link, with
        the content read up to ``limit`` bytes (None: its SHA-256 instead);
        None when the name is free."""
        path, dir_fd = self._where(fd, name)
        try:
            handle = os.open(
                path, os.O_RDONLY | _NOFOLLOW | _NONBLOCK | _CLOEXEC, dir_fd=dir_fd
            )
        except FileNotFoundError:
            return None
        with os.fdopen(handle, "rb") as stream:
            info = os.fstat(handle)
            if not stat.S_ISREG(info.st_mode):
                return info, b""
            if limit is not None:
                return info, stream.read(limit + 1)
            sha = hashlib.sha256()
            for chunk in iter(lambda: stream.read(1 << 16), b""):
                sha.update(chunk)
            return info, sha.hexdigest()

    def _manifest(self, fd: int | None) -> dict[str, str]:
        files: dict[str, str] | None = None
        problem: str | None = None
        try:
            found = self._read(fd, MANIFEST, MAX_MANIFEST_BYTES)
        except OSError as exc:  # a link (ELOOP) or unreadable
            problem = f"cannot be read safely ({exc.strerror or exc})"
        else:
            if found is not None:
                files, problem = trusted(*found)
        if problem is None:
            return files or {}
        if self.overwrite:
            return {}
        raise OutputExistsError(
            f"{str(self.path / MANIFEST)!r} {problem}, so the files it lists cannot "
            f"be trusted as zdcontrol's; remove it, or pass {self.override} to "
            "replace what is in the way"
        )

    # -- what is in the way -------------------------------------------------
    def _obstacle(self, fd: int | None, name: str, manifest: dict) -> str | None:
        """Why ``name`` may not be replaced, or None when it may."""
        path, dir_fd = self._where(fd, name)
        try:
            info = os.stat(path, dir_fd=dir_fd, follow_symlinks=False)
        except FileNotFoundError:
            return None
        if stat.S_ISDIR(info.st_mode):
            raise OutputExistsError(
                f"{str(self.path / name)!r} is a directory where zdcontrol writes a "
                "file; move it away or choose another directory"
            )
        if stat.S_ISLNK(info.st_mode):
            reason = "is a symbolic link (zdcontrol never writes through one)"
        elif not stat.S_ISREG(info.st_mode):
            reason = "is not a regular file"
        elif name not in manifest:
            reason = f"was not written by zdcontrol (it is not in {MANIFEST})"
        else:
            try:
                found = self._read(fd, name, None)
            except OSError:
                found = None
            if found is not None and found[1] == manifest[name]:
                return None
            reason = "was changed since zdcontrol wrote it"
        return None if self.overwrite else reason

    def _refuse(self, name: str, reason: str, others: int = 0) -> OutputExistsError:
        more = f" (and {others} more file(s))" if others else ""
        return OutputExistsError(
            f"{str(self.path / name)!r} {reason}{more}; move it away, or pass "
            f"{self.override} to replace it"
        )

    def check(self, names: Iterable[str]) -> None:
        """Check, before the work, that every file can be written.

        Parameters
        ----------
        names : iterable of str
            The file names about to be written.

        Returns
        -------
        None

        Raises
        ------
        ArgumentError
            For a name that is not a plain file name.
        OutputExistsError
            If one of them would replace what zdcontrol may not replace
            (without ``overwrite``); the message names the first and counts
            the others.
        UnsafeDirectoryError
            If others can now write into the directory.
        """
        names = [_check_file_name(n) for n in names]
        with self._opened() as fd:
            manifest = self._manifest(fd)
            found = [(n, r) for n in names if (r := self._obstacle(fd, n, manifest))]
        if found:
            raise self._refuse(*found[0], others=len(found) - 1)

    # -- writing ------------------------------------------------------------
    def _replace(self, fd: int | None, name: str, data: bytes) -> None:
        dest, dir_fd = self._where(fd, name)
        for _attempt in range(8):
            tmp = self._where(fd, f".{name}.{secrets.token_hex(8)}.zdtmp")[0]
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC
            try:
                handle = os.open(tmp, flags, 0o666, dir_fd=dir_fd)
            except FileExistsError:
                continue
            break
        else:  # pragma: no cover - eight 64-bit collisions
            raise OutputError(f"cannot create a temporary file in {str(self.path)!r}")
        try:
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.replace(tmp, dest, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=dir_fd)
            raise

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Write ``data`` to the file ``name`` (see the module's rules).

        Parameters
        ----------
        name : str
            A plain file name (no directory part).
        data : bytes
            The content.

        Returns
        -------
        pathlib.Path
            ``self.path / name``, written and recorded in the manifest.

        Raises
        ------
        ArgumentError
            For a name that is not a plain file name.
        ArgumentTypeError
            If ``data`` is not bytes.
        OutputExistsError
            If something zdcontrol may not replace is in the way (without
            ``overwrite``), or a directory.
        UnsafeDirectoryError
            If others can write into the directory.
        OutputError
            If the file cannot be written (the message names it and the
            reason).
        """
        name = _check_file_name(name)
        if not isinstance(data, bytes | bytearray):
            raise ArgumentTypeError(f"data must be bytes, got {type(data).__name__}")
        data = bytes(data)
        with self._opened() as fd:
            manifest = self._manifest(fd)
            reason = self._obstacle(fd, name, manifest)
            if reason:
                raise self._refuse(name, reason)
            try:
                self._replace(fd, name, data)
                manifest[name] = digest(data)
                self._replace(fd, MANIFEST, manifest_bytes(manifest))
            except OSError as exc:
                raise OutputError(
                    f"cannot write {str(self.path / name)!r} "
                    f"({exc.strerror or exc}); choose a writable directory"
                ) from None
        return self.path / name

    def write_text(self, name: str, text: str) -> Path:
        """Write ``text`` (UTF-8) to the file ``name``; see :meth:`write_bytes`.

        Parameters
        ----------
        name : str
            As :meth:`write_bytes`.
        text : str
            The content, encoded as UTF-8.

        Returns
        -------
        pathlib.Path
            As :meth:`write_bytes`.

        Raises
        ------
        ArgumentTypeError
            If ``text`` is not a str.
        OutputExistsError, UnsafeDirectoryError, OutputError
            As :meth:`write_bytes`.
        """
        if not isinstance(text, str):
            raise ArgumentTypeError(f"text must be a str, got {type(text).__name__}")
        return self.write_bytes(name, text.encode("utf-8"))

    def save_figure(self, name: str, figure, *, dpi: int = 110) -> Path:
        """Write a matplotlib figure, in the format of the name's suffix.

        Parameters
        ----------
        name : str
            A plain file name ending in ``.png``, ``.pdf``, ``.svg``...
        figure : matplotlib.figure.Figure
            The figure.
        dpi : int, default 110
            Resolution.

        Returns
        -------
        pathlib.Path
            ``self.path / name``, holding the rendered figure.

        Raises
        ------
        OutputExistsError, UnsafeDirectoryError, OutputError
            As :meth:`write_bytes`.
        """
        name = _check_file_name(name)
        return self.write_bytes(name, figure_bytes(figure, name, dpi=dpi))


def figure_bytes(figure, name: str, *, dpi: int = 110) -> bytes:
    """A matplotlib figure rendered in the format of a file name's suffix.

    What :meth:`OutputDirectory.save_figure` writes, for a figure drawn in one
    process and written by another.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        The figure.
    name : str
        A file name ending in ``.png``, ``.pdf``, ``.svg``... (no suffix: PNG).
    dpi : int, default 110
        Resolution.

    Returns
    -------
    bytes

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> figure_bytes(Figure(figsize=(1, 1)), "plot.png", dpi=20)[:4]
    b'\\x89PNG'
    """
    buffer = io.BytesIO()
    figure.savefig(buffer, format=Path(name).suffix[1:] or "png", dpi=dpi)
    return buffer.getvalue()


def output_directory(
    out, *, overwrite: bool = False, create: bool = True
) -> OutputDirectory:
    """``out`` as an :class:`OutputDirectory` (a path, or one already made).

    Parameters
    ----------
    out : str, os.PathLike or OutputDirectory
        The directory; an :class:`OutputDirectory` is returned as it is (its
        own ``overwrite`` applies).
    overwrite : bool, default False
        For a path: see :class:`OutputDirectory`.
    create : bool, default True
        For a path: see :class:`OutputDirectory`.

    Returns
    -------
    OutputDirectory

    Raises
    ------
    ArgumentError
        If ``overwrite=True`` is given with an :class:`OutputDirectory`
        (give it to the directory instead).
    ArgumentTypeError, OutputError, UnsafeDirectoryError
        As :class:`OutputDirectory`.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = output_directory(tmp)
    ...     output_directory(out) is out
    True
    """
    if isinstance(out, OutputDirectory):
        if overwrite:
            raise ArgumentError(
                "overwrite=True was given with an OutputDirectory; create the "
                "OutputDirectory with overwrite=True instead"
            )
        return out
    return OutputDirectory(out, overwrite=overwrite, create=create)
