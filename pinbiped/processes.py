"""Child processes that do not outlive their parent: the process pool of sweeps and
restarts, forked workers for the starts of one solve, and helper servers (the viewer's
meshcat server)."""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import BrokenExecutor, ProcessPoolExecutor
from typing import Any, TypeVar

from .errors import ExecutorError

__all__ = ["die_with_parent", "forked_map", "free_cores", "process_pool"]

T = TypeVar("T")
_TASKS: Sequence[Callable[[], Any]] = ()  # forked_map's tasks, inherited by its workers

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int) -> None:
    """In a child of process ``parent``: be SIGKILLed when it dies (Linux; elsewhere a no-op
    but for the check). Exits at once if ``parent`` has died already."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def _worker_init(parent: int) -> None:
    """Pool worker initializer.

    - Ctrl-C (sent to the whole process group) ends the worker silently; the parent
      reports the interruption, once. The worker starts with SIGINT blocked (see
      :class:`_WorkerPool`), so a Ctrl-C during its start-up waits for this handler.
    - SIGTERM kills it: the pool terminates the other workers when one dies, and a
      forked copy of the parent's SIGTERM handler would instead raise in the worker,
      which then blocks for ever sending that exception back on a pipe nobody reads.
    - It is killed when the parent dies (no orphan keeps solving or blocks).
    """
    signal.signal(signal.SIGINT, lambda signum, frame: os._exit(130))
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(parent)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


class _WorkerPool(ProcessPoolExecutor):
    """Workers are started (inside ``submit``) with SIGINT blocked, which they inherit
    until their initializer has installed the quiet handler: otherwise a Ctrl-C while a
    worker boots raises KeyboardInterrupt there, with a traceback.

    ``shutdown`` does not wait for ever on a pool a worker died in: a worker that exits
    (Ctrl-C) or is killed (OOM) while it holds the task queue's lock leaves the others
    blocked on that lock, and ProcessPoolExecutor's shutdown joins them; they are killed.
    """

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        processes = list((self._processes or {}).values())
        manager: threading.Thread | None = getattr(self, "_executor_manager_thread", None)
        super().shutdown(wait=False, cancel_futures=cancel_futures)
        if not wait:
            return
        while alive := [p for p in processes if p.is_alive()]:
            if any(p.exitcode not in (None, 0) for p in processes):  # one died: the pool is lost
                for p in alive:
                    p.kill()
            time.sleep(0.01)
        if manager is not None:
            manager.join()

    def kill_workers(self) -> None:
        """SIGKILL every worker (an interrupted parent does not wait for their tasks)."""
        for process in list((self._processes or {}).values()):
            process.kill()

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            return super().submit(fn, *args, **kwargs)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A local process pool whose workers leave Ctrl-C to the parent, end on the pool's
    SIGTERM and do not outlive the parent (see ``_worker_init``)."""
    return _WorkerPool(max_workers=workers, initializer=_worker_init, initargs=(os.getpid(),))


def free_cores() -> int:
    """Cores this process may fork workers onto: those it may run on (Linux), or 1 where a
    fork is not safe or would oversubscribe: outside Linux, in a child of
    multiprocessing (a pool worker of a sweep, of the caller's own pool or of Dask), or
    with another Python thread running (a notebook's kernel, the caller's threads)."""
    if not sys.platform.startswith("linux") or multiprocessing.parent_process() is not None:
        return 1
    if threading.active_count() > 1:
        return 1
    return len(os.sched_getaffinity(0))


def _run_task(index: int) -> Any:
    return _TASKS[index]()


def forked_map(tasks: Sequence[Callable[[], T]], workers: int) -> list[T]:
    """Each task's result, in order, computed on up to ``workers`` forked processes (which
    inherit the tasks, so they need not be picklable; their results must be), or in this
    process if ``workers`` < 2 or there is one task. Workers leave Ctrl-C to the parent
    and die with it (:func:`process_pool`'s workers), and are killed if it is interrupted
    (a SIGTERM or SIGINT to the parent alone would otherwise wait for their tasks)."""
    global _TASKS
    if workers < 2 or len(tasks) < 2:
        return [task() for task in tasks]
    _TASKS = tasks
    context = multiprocessing.get_context("fork")
    try:
        with _WorkerPool(
            max_workers=min(workers, len(tasks)),
            mp_context=context,
            initializer=_worker_init,
            initargs=(os.getpid(),),
        ) as pool:
            try:
                return list(pool.map(_run_task, range(len(tasks))))
            except BrokenExecutor:
                raise ExecutorError("a worker process died (killed, or out of memory)") from None
            except BaseException:  # a signal to this process alone: its workers solve on
                pool.kill_workers()
                raise
    finally:
        _TASKS = ()
