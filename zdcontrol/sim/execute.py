"""Where the runs happen: chunks of a plan, serially or on an executor.

:func:`chunks` splits a plan's runs into :class:`~.backends.base.Chunk`
objects and :func:`execute` runs them with a prepared backend: in this
process (serially, or on threads: the numba kernels release the GIL), on a
:class:`concurrent.futures.Executor` (a process pool: the backend is
pickled, the compiled loop carries its source), with ``executor=n`` on a
process pool of its own, or on a ``dask.distributed`` Client (the backend
is scattered to every worker once). Each run is integrated by itself,
whatever chunk it is in, so the executor and the chunk size never change
the numbers. Results come back in run order.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable
from concurrent.futures import (
    FIRST_COMPLETED,
    Executor,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)

from ..exceptions import ArgumentError
from .backends.base import Backend, Chunk
from .plan import RunPlan, is_client

__all__ = ["Progress", "chunks", "execute"]


class Progress:
    """tqdm when installed, else a counter on stderr; silent when disabled."""

    def __init__(self, total: int, enabled: bool, desc: str):
        self.total, self.done, self.bar, self.enabled = total, 0, None, enabled
        self.desc = desc
        if enabled:
            try:
                from tqdm.auto import tqdm
            except ImportError:
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(total=total, desc=desc, unit="run")

    def update(self, n: int):
        """Count ``n`` more finished runs."""
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.enabled:
            sys.stderr.write(f"\r{self.desc}: {self.done}/{self.total} runs")
            sys.stderr.flush()

    def close(self):
        """End the display."""
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            sys.stderr.write("\n")


def chunk_of(plan: RunPlan, a: int, b: int, outputs=None, store_states=True) -> Chunk:
    """The runs ``a..b-1`` of a plan as a chunk.

    Parameters
    ----------
    plan : RunPlan
    a, b : int
        The first run and the end.
    outputs : array_like of int, optional
        Output rows to keep (None: all).
    store_states : bool, default True

    Returns
    -------
    Chunk
    """
    return Chunk(
        a,
        plan.timepts,
        plan.inputs,
        plan.initial_states[a:b],
        plan.params[a:b],
        plan.options,
        outputs,
        store_states,
    )


def chunks(
    plan: RunPlan, size: int | None = None, outputs=None, store_states: bool = True
) -> list[Chunk]:
    """A plan's runs in chunks of ``size`` (default: the plan's, or ~50 chunks).

    Parameters
    ----------
    plan : RunPlan
    size : int, optional
    outputs : array_like of int, optional
    store_states : bool, default True

    Returns
    -------
    list of Chunk
    """
    size = size or plan.chunksize or max(1, plan.nruns // 50)
    return [
        chunk_of(plan, a, min(a + size, plan.nruns), outputs, store_states)
        for a in range(0, plan.nruns, size)
    ]


def work(backend: Backend, chunk: Chunk, post: Callable | None = None):
    """A worker's task: one chunk's runs (and ``post`` of them).

    Parameters
    ----------
    backend : Backend
    chunk : Chunk
    post : callable, optional
        Applied to the chunk's :class:`~zdcontrol.sim.response.Runs` in the
        worker (the Monte Carlo summary), so that only its result travels.

    Returns
    -------
    object
    """
    runs = backend.run(chunk)
    return runs if post is None else post(runs, chunk)


def _quiet_worker():
    # Ctrl-C goes to the parent, which cancels the pending chunks; a worker
    # that received it too would print its traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _own_pool(n: int, nchunks: int) -> ProcessPoolExecutor:
    context = None
    if "fork" in multiprocessing.get_all_start_methods() and os.name != "nt":
        context = multiprocessing.get_context("fork")
    return ProcessPoolExecutor(
        min(n, nchunks), mp_context=context, initializer=_quiet_worker
    )


#: Seconds between two looks at a pending interruption while chunks run.
POLL = 0.05


class _Interruption:
    """Ctrl-C while chunks run elsewhere, noted by a flag and raised once.

    Python raises ``KeyboardInterrupt`` wherever the main thread happens to
    be when SIGINT arrives; inside a weakref callback or a finalizer it is
    printed as ignored and lost, so the sweep would go on. While pooled
    chunks run, the handler only notes the signal; the waiting loop looks at
    the note every :data:`POLL` seconds, cancels the pending chunks and
    raises ``KeyboardInterrupt`` once. Only the default handler, in the main
    thread, is replaced (and restored after).
    """

    def __init__(self):
        self.pending = False
        self.previous = None

    def __enter__(self) -> _Interruption:
        main = threading.current_thread() is threading.main_thread()
        if main and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self.previous = signal.signal(signal.SIGINT, self._note)
        return self

    def _note(self, signum, frame) -> None:
        self.pending = True

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if SIGINT arrived."""
        if self.pending:
            self.pending = False
            raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        if self.pending and exc[0] is None:
            self.check()


def _on_pool(pool, backend, parts, post, progress) -> list:
    futures = {pool.submit(work, backend, c, post): i for i, c in enumerate(parts)}
    results: list = [None] * len(parts)
    pending = set(futures)
    try:
        with _Interruption() as interruption:
            while pending:
                done, pending = wait(pending, POLL, FIRST_COMPLETED)
                for future in done:
                    i = futures[future]
                    results[i] = future.result()
                    progress(parts[i].size)
                interruption.check()
    except BaseException:
        for future in futures:
            future.cancel()
        raise
    return results


def _on_client(client, backend, parts, post, progress) -> list:
    from distributed import wait as client_wait

    try:
        [shared] = client.scatter([backend], broadcast=True, hash=False)
    except Exception as exc:
        raise ArgumentError(
            f"the dask Client cannot reach its cluster ({type(exc).__name__}: {exc}); "
            "check the scheduler, or connect a new Client"
        ) from exc
    futures = [client.submit(work, shared, c, post, pure=False) for c in parts]
    order = {f.key: i for i, f in enumerate(futures)}
    results: list = [None] * len(parts)
    pending = set(futures)
    try:
        with _Interruption() as interruption:
            while pending:
                try:
                    client_wait(list(pending), POLL, "FIRST_COMPLETED")
                except TimeoutError:
                    pass
                for future in [f for f in pending if f.done()]:
                    pending.discard(future)
                    i = order[future.key]
                    results[i] = future.result()
                    progress(parts[i].size)
                interruption.check()
    finally:
        client.cancel([f for f in futures if not f.done()])
    return results


def execute(
    backend: Backend,
    parts: list[Chunk],
    executor=None,
    *,
    post: Callable | None = None,
    threads: int | None = None,
    progress: Progress | None = None,
) -> list:
    """Run chunks with a backend, in order.

    Parameters
    ----------
    backend : Backend
        The prepared backend.
    parts : list of Chunk
        The chunks.
    executor : None, int, Executor or dask Client, optional
        None: in this process (on ``threads`` threads when given); an int:
        a process pool of that many workers (at most one per chunk); an
        Executor or a Client: as they are.
    post : callable, optional
        ``post(runs, chunk)`` applied to each chunk in its worker.
    threads : int, optional
        Threads for the in-process runs.
    progress : Progress, optional
        Updated per finished chunk.

    Returns
    -------
    list
        One result per chunk (a :class:`~zdcontrol.sim.response.Runs`, or
        ``post``'s), in chunk order.
    """
    update = progress.update if progress is not None else (lambda n: None)
    if not parts:
        return []
    if is_client(executor):
        return _on_client(executor, backend, parts, post, update)
    if isinstance(executor, Executor):
        return _on_pool(executor, backend, parts, post, update)
    if isinstance(executor, int):
        with _own_pool(executor, len(parts)) as pool:
            try:
                return _on_pool(pool, backend, parts, post, update)
            except BaseException:
                pool.shutdown(wait=False, cancel_futures=True)
                raise
    if threads is not None and threads > 1 and len(parts) > 1:
        with ThreadPoolExecutor(min(threads, len(parts))) as pool:
            return _on_pool(pool, backend, parts, post, update)
    results = []
    for chunk in parts:
        results.append(work(backend, chunk, post))
        update(chunk.size)
    return results
