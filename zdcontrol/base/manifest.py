"""The manifest of a directory zdcontrol writes into: what it wrote there.

``.zdcontrol-manifest.json`` lists the files zdcontrol wrote in a directory
with the SHA-256 of their content (format 1: ``{"format": 1, "written_by":
"zdcontrol", "files": {name: sha256}}``). :class:`~zdcontrol.base.files.OutputDirectory`
replaces a file only when the manifest lists it with its current content,
and trusts the manifest only when it is a small regular file owned by the
user (:func:`trusted`).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat

__all__ = [
    "MANIFEST",
    "MANIFEST_FORMAT",
    "MAX_MANIFEST_BYTES",
    "digest",
    "manifest_bytes",
    "parse_manifest",
    "trusted",
]

#: The manifest's name in every directory zdcontrol writes into.
MANIFEST = ".zdcontrol-manifest.json"

#: The manifest format written and read.
MANIFEST_FORMAT = 1

#: The largest manifest read.
MAX_MANIFEST_BYTES = 1 << 20

_POSIX = os.name == "posix"


def digest(data: bytes) -> str:
    """The SHA-256 of a file's content, as the manifest lists it."""
    return hashlib.sha256(data).hexdigest()


def trusted(info: os.stat_result, data: bytes) -> tuple[dict | None, str | None]:
    """The files a manifest lists, or why it cannot be trusted."""
    if _POSIX and info.st_uid != os.getuid():
        return None, f"is owned by another user (uid {info.st_uid})"
    if not stat.S_ISREG(info.st_mode) or len(data) > MAX_MANIFEST_BYTES:
        return None, "is not a small regular file"
    files = parse_manifest(data)
    return files, None if files is not None else "is not a zdcontrol manifest"


def parse_manifest(data: bytes) -> dict[str, str] | None:
    """The files a manifest's content lists (name: SHA-256), or None if malformed.

    Examples
    --------
    >>> parse_manifest(manifest_bytes({"a.csv": "0" * 64}))
    {'a.csv': '0000000000000000000000000000000000000000000000000000000000000000'}
    >>> parse_manifest(b'{"format": 2, "files": {}}') is None
    True
    """
    try:
        content = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        return None
    if not isinstance(content, dict) or content.get("format") != MANIFEST_FORMAT:
        return None
    files = content.get("files")
    if not isinstance(files, dict) or not all(
        isinstance(k, str)
        and isinstance(v, str)
        and len(v) == 64
        and all(c in "0123456789abcdef" for c in v)
        for k, v in files.items()
    ):
        return None
    return dict(files)


def manifest_bytes(files: dict[str, str]) -> bytes:
    """The content of a manifest listing ``files`` (name: SHA-256)."""
    content = {
        "format": MANIFEST_FORMAT,
        "written_by": "zdcontrol",
        "files": dict(sorted(files.items())),
    }
    return (json.dumps(content, indent=1) + "\n").encode("utf-8")
