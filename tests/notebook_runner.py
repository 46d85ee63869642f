"""Execute the teaching notebooks; refresh their stored outputs.

The notebooks in ``notebooks/`` are stored WITH their outputs, so that a
student sees the figures on the repository's web page. After changing a
notebook (or code whose numbers it prints), refresh them from the
repository's root::

    python -m tests.notebook_runner            # all nine
    python -m tests.notebook_runner 03 07      # the ones whose name starts so

Each notebook runs in a fresh kernel with ``ZDCONTROL_WIDGETS=off`` (the
sliders of :func:`zdcontrol.explore` become static figures), Matplotlib's
inline backend and a fixed hash seed; ``tests/test_notebooks.py`` runs them
the same way and compares the numbers with the stored ones.

Ctrl-C stops the run: nbclient's own SIGINT handler only shuts the kernel
down (the cell then fails and the next notebook starts); this runner turns it
into a :class:`KeyboardInterrupt` after the kernel is gone.
"""

from __future__ import annotations

import asyncio
import os
import signal
import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
TIMEOUT = 600


class _Client(NotebookClient):
    """nbclient's client, with Ctrl-C that stops the caller too."""

    interrupted = False
    _stopping: asyncio.Future | None = None

    def _take_sigint(self, notebook=None) -> None:
        loop = asyncio.get_event_loop()
        try:
            loop.add_signal_handler(signal.SIGINT, self._interrupt)
        except (RuntimeError, NotImplementedError):  # not the main thread
            pass

    def _interrupt(self) -> None:
        self.interrupted = True
        self._stopping = asyncio.ensure_future(self._async_cleanup_kernel())


def kernel_env() -> dict[str, str]:
    """The environment of the kernels: the caller's, made deterministic."""
    env = dict(os.environ)
    env["ZDCONTROL_WIDGETS"] = "off"
    env["PYTHONHASHSEED"] = "0"
    env.pop("MPLBACKEND", None)  # the notebooks use the inline backend
    path = env.get("PYTHONPATH", "")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), path) if p)
    return env


def execute(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Run a notebook top to bottom in a fresh kernel, in place.

    Raises nbclient's ``CellExecutionError`` for a cell that raises, and
    :class:`KeyboardInterrupt` when the run was interrupted.
    """
    client = _Client(
        nb,
        timeout=TIMEOUT,
        kernel_name="python3",
        record_timing=False,
        store_widget_state=False,
        resources={"metadata": {"path": str(NOTEBOOK_DIR)}},
    )
    client.on_notebook_start = client._take_sigint
    try:
        client.execute(env=kernel_env())
    except BaseException:
        if client.interrupted:
            raise KeyboardInterrupt from None
        raise
    if client.interrupted:
        raise KeyboardInterrupt
    return nb


def refresh(path: Path) -> None:
    """Execute one notebook and store it with its outputs."""
    nb = nbformat.read(path, as_version=4)
    execute(nb)
    nb.metadata.pop("widgets", None)
    nbformat.write(nb, path)


def main(argv: list[str]) -> int:
    chosen = [
        p for p in NOTEBOOKS if not argv or any(p.name.startswith(a) for a in argv)
    ]
    if not chosen:
        print(f"no notebook matches {argv}", file=sys.stderr)
        return 2
    for path in chosen:
        print(f"refreshing {path.name}", flush=True)
        refresh(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
