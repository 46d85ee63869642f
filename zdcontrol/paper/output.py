"""The output directory of ``zdcontrol reproduce`` and ``zdcontrol compare``.

Both write through :class:`~zdcontrol.base.files.OutputDirectory` (no write
through a link, no file replaced that zdcontrol did not write, no directory
others can write into) and check every file they will write before anything
is simulated, so that a bad ``--out`` fails at once.
"""

from __future__ import annotations

import os
from collections.abc import Iterable

from ..base.files import OutputDirectory, output_directory

__all__ = ["prepare_out"]


def prepare_out(
    out: str | os.PathLike | OutputDirectory,
    names: Iterable[str] = (),
    *,
    overwrite: bool = False,
) -> OutputDirectory:
    """Create ``out`` if needed and check that ``names`` can be written there.

    Parameters
    ----------
    out : path or OutputDirectory
        The output directory.
    names : iterable of str, optional
        The files about to be written.
    overwrite : bool, default False
        Replace files zdcontrol did not write (see
        :class:`~zdcontrol.base.files.OutputDirectory`).

    Returns
    -------
    OutputDirectory
        The directory, to write through.

    Raises
    ------
    OutputError
        If the directory cannot be created or is not a directory; the message
        names it, the reason and the fix.
    OutputExistsError
        If one of ``names`` is a file zdcontrol did not write (or one changed
        since, or a link), without ``overwrite``.
    UnsafeDirectoryError
        If others can write into the directory.

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     out = prepare_out(os.path.join(tmp, "results"), ["report.md"])
    ...     out.path.is_dir()
    True
    """
    directory = output_directory(out, overwrite=overwrite)
    directory.check(names)
    return directory
