"""The output directory of ``zdcontrol reproduce`` and ``zdcontrol compare``."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["prepare_out"]


def prepare_out(out: str | os.PathLike) -> Path:
    """Create ``out`` if needed and check that a file can be written there.

    Called before anything is simulated, so that a bad ``--out`` fails at once.

    Parameters
    ----------
    out : path
        The output directory.

    Returns
    -------
    pathlib.Path
        The directory.

    Raises
    ------
    OSError
        If the directory cannot be created or written; the message names the
        directory, the reason and the fix.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     prepare_out(tmp + "/results").is_dir()
    True
    """
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".zdcontrol-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OSError(
            f"cannot write the results to {str(path)!r} ({exc.strerror or exc}); "
            "choose another --out directory"
        ) from exc
    return path
