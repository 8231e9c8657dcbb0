"""One function over many items, in order, in worker processes: the pool every command with
independent items uses (conversion, checks, statistics, synthetic scenes, simulated trials).

`parallel_map(function, items, workers=, state=, spawn=, backend=)` yields ``function(item)``
in item order. The shared objects a function needs (a reader and writer, a renderer's
settings) go in `state`, which every worker receives once; the function reads it with
`worker_state()`. A worker that dies (killed, out of memory, a crash in C code) raises
`WorkerDied` at once. The workers are processes of this machine, or with
``Backend("ray", address)`` actors of a Ray cluster (`semgrasp.core.ray_backend`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from semgrasp.core.errors import SemgraspError

_STATE: dict[str, Any] = {}


@dataclass(frozen=True)
class Backend:
    """Where `parallel_map` runs its workers: ``local`` (processes of this machine) or ``ray``
    (actors of the Ray cluster at `address`; a private Ray instance on this machine when
    `address` is None)."""

    name: str = "local"
    address: str | None = None


LOCAL = Backend()
BACKENDS = ("local", "ray")


def initialise_worker(state: dict[str, Any], workers: int = 1) -> None:
    """Make `state` this process's `worker_state()` (in a worker, before its first item)."""
    _STATE.clear()
    _STATE.update(state)
    _share_cores(workers)


def _initialise_pool_worker(state: dict[str, Any], workers: int, parent: int) -> None:
    """`initialise_worker` in a worker process of a pool, which must not outlive the command:
    SIGTERM and SIGHUP end it at once (a forked worker inherits the command's handlers, which
    turn them into an exception it would report as a result), and on Linux the death of its
    parent (process `parent`), however it died, sends it SIGTERM."""
    import signal

    for number in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(number, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        if os.getppid() != parent:  # the parent died before the request: nobody will end us
            os._exit(1)
    initialise_worker(state, workers)


def _share_cores(workers: int) -> None:
    """Give each of `workers` processes its share of the cores for torch / OpenMP threads
    (unless ``OMP_NUM_THREADS`` says otherwise): with every worker on all cores, their threads
    oversubscribe the machine and spin against each other."""
    if workers <= 1 or "OMP_NUM_THREADS" in os.environ:
        return
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    threads = max(1, (cores or 1) // workers)
    os.environ["OMP_NUM_THREADS"] = str(threads)  # for torch imported from here on
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def _context(spawn: bool = False) -> multiprocessing.context.BaseContext:
    # fork: workers inherit the prepared reader / writer without pickling; elsewhere spawn.
    # `spawn` forces fresh processes, for work (SAPIEN rendering) that must not inherit a
    # parent's threads or driver state.
    method = "fork" if sys.platform.startswith("linux") and not spawn else "spawn"
    return multiprocessing.get_context(method)


def parallel_map(
    function: Callable[[Any], Any],
    items: list[Any],
    *,
    workers: int | str,
    state: dict[str, Any],
    spawn: bool = False,
    backend: Backend = LOCAL,
    fresh: bool = False,
) -> Iterator[Any]:
    """Yield ``function(item)`` for every item, in order, using `workers` processes.

    With `spawn`, the workers are fresh processes (`function` and `state` must pickle); Ray
    workers always are. With `fresh` (and `spawn`), one worker is a spawned process too, never
    this one: for work whose results depend on the state of the process that runs it (PhysX
    contacts can differ in the last bits in a long-lived process).

    `function` reads shared objects (reader, writer) from the module-level state, set to
    `state` in every worker (and in this process when ``workers == 1``). The worker processes
    start when this is called (before the caller starts threads such as a progress bar);
    closing the returned generator stops them. `workers` ``"auto"``: `resolve_workers`.
    """
    workers = resolve_workers(workers, len(items), spawn=spawn, backend=backend)
    if backend.name == "ray":
        from semgrasp.core.ray_backend import ray_map

        return ray_map(function, items, workers=workers, state=state, address=backend.address)
    if (workers <= 1 or len(items) <= 1) and not (fresh and spawn):
        initialise_worker(state)
        return (function(item) for item in items)
    return _PoolResults(function, items, workers, state, spawn)


class WorkerDied(SemgraspError):
    """A worker process ended without returning (killed, out of memory, a crash in C code)."""


class _PoolResults:
    """The in-order results of a worker pool; `close()` (or exhaustion) stops the workers.

    A worker that dies makes the next result raise `WorkerDied` at once (a
    `concurrent.futures` pool notices a lost process; `multiprocessing.Pool` would wait for
    its result forever).
    """

    def __init__(
        self,
        function: Callable[[Any], Any],
        items: list[Any],
        workers: int,
        state: dict,
        spawn: bool = False,
    ) -> None:
        from concurrent.futures import ProcessPoolExecutor

        self._pool = ProcessPoolExecutor(
            workers,
            mp_context=_context(spawn),
            initializer=_initialise_pool_worker,
            initargs=(state, workers, os.getpid()),
        )
        chunk = max(1, min(8, len(items) // (workers * 8)))
        self._results = self._pool.map(function, items, chunksize=chunk)

    def __iter__(self) -> Iterator[Any]:
        return self

    def __next__(self) -> Any:
        from concurrent.futures.process import BrokenProcessPool

        try:
            return next(self._results)
        except BrokenProcessPool:
            self.close()
            raise WorkerDied(
                "a worker process died before finishing its items (killed, or out of memory)"
            ) from None
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        # Stop the workers now, not after their current items (``shutdown`` alone would wait).
        for process in list((getattr(self._pool, "_processes", None) or {}).values()):
            if process.is_alive():
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


def worker_state() -> dict[str, Any]:
    """The `state` mapping given to `parallel_map`, inside the function it runs."""
    return _STATE


AUTO = "auto"
MIN_ITEMS_PER_WORKER = 8  # fewer items per worker: starting one costs more than it gives
WORKER_MEMORY = 768 * 2**20  # bytes one conversion worker may hold (a large image, maps, codecs)


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, not the machine's count)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def available_memory() -> int | None:
    """Bytes of memory available to new processes (``MemAvailable``), None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def fork_is_safe() -> bool:
    """Whether forking this process is safe: no other Python thread, and torch not imported
    (its OpenMP pool, once started, leaves a forked child deadlocked). A command line process
    forks its workers before any of that; a process that trained a model first does not."""
    import threading

    return threading.active_count() == 1 and "torch" not in sys.modules


OVERSUBSCRIPTION = 4  # worker processes per usable core at most, whatever --workers asks


def resolve_workers(
    workers: int | str, items: int, *, spawn: bool = False, backend: Backend = LOCAL
) -> int:
    """The worker count for `items` items: `workers` as given — but never more than the
    items, nor on this machine more than `OVERSUBSCRIPTION` workers per usable core (a
    process each) — or for ``"auto"`` the usable cores, capped so each worker gets at least
    `MIN_ITEMS_PER_WORKER` items and `WORKER_MEMORY` bytes of the available memory; at least
    1. ``auto`` stays in this process (1) where forked workers are not safe (`fork_is_safe`;
    `spawn` workers always are). On Ray, ``auto`` is the cluster's CPUs, capped by the items
    the same way."""
    if workers != AUTO:
        count = min(int(workers), max(items, 1))
        if backend.name != "ray":
            count = min(count, OVERSUBSCRIPTION * usable_cores())
        return max(1, count)
    if backend.name == "ray":
        from semgrasp.core.ray_backend import cluster_cpus

        return max(1, min(cluster_cpus(backend.address), items // MIN_ITEMS_PER_WORKER))
    if not spawn and _context(False).get_start_method() == "fork" and not fork_is_safe():
        return 1
    memory = available_memory()
    by_memory = memory // WORKER_MEMORY if memory is not None else usable_cores()
    return max(1, min(usable_cores(), items // MIN_ITEMS_PER_WORKER, by_memory))
