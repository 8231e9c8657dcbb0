"""`parallel_map` on a Ray cluster: the ``--backend ray [--address ADDR]`` of the commands
whose work is independent items (synth, augment, convert, sim grasp, sim viewpoint, eval
task-grasp).

Each worker is a Ray actor (one CPU) that receives the map's `state` once, sets the
``SEMGRASP_*`` environment of the calling process (the output folders whose ledgers record
what it writes) and its working directory, and then runs the function on the items it is
given; results come back in item order, so the records and files are those of a local run.
The workers write their files themselves: on several machines the output folder must be on
a file system they all mount at the same path (docs/cluster.md).

Without an address a private Ray instance is started on this machine (loopback only, the
usable cores, no dashboard, no usage reporting) and stopped when the process ends; a process
already connected to Ray (``ray.init`` called by the user) keeps its connection.
"""

from __future__ import annotations

import atexit
import logging
import os
from collections.abc import Callable, Iterator
from typing import Any

from semgrasp.core.errors import SemgraspError

OBJECT_STORE_BYTES = 512 * 2**20  # the private instance's shared memory: states and results


def connect(address: str | None) -> Any:
    """The `ray` module, connected to the cluster at `address` or to a private local instance."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no network at run time
    if not address or _host(address) in LOOPBACK:
        # Ray's switch for a single-machine instance on the loopback address (read when ray
        # is first imported; its name says macOS and Windows, where that is the default).
        # Without it Ray replaces a loopback address by the machine's network address.
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        raise SemgraspError(
            "--backend ray needs Ray: install the cluster extra (pip install 'semgrasp[cluster]')"
        ) from None
    if address:
        _check_reachable(address)
    if ray.is_initialized():
        return ray
    options: dict[str, Any] = {"logging_level": logging.ERROR, "log_to_driver": False}
    try:
        if address:
            ray.init(address=address, **options)
        else:
            from semgrasp.core.parallel import usable_cores

            ray.init(
                num_cpus=usable_cores(),
                include_dashboard=False,
                object_store_memory=OBJECT_STORE_BYTES,
                _node_ip_address="127.0.0.1",
                **options,
            )
    except (OSError, RuntimeError, ValueError, SystemExit) as error:  # ConnectionError too
        where = f"the Ray cluster at {address}" if address else "a local Ray instance"
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        if isinstance(error, SystemExit):  # Ray exits the process when it gives up
            first = "Ray gave up waiting for the head's services"
        raise SemgraspError(
            f"--backend ray: could not connect to {where} ({first}); "
            + ("check --address (host:port of the head, or ray://host:10001)" if address else "")
        ) from None
    atexit.register(ray.shutdown)
    return ray


CONNECT_TIMEOUT_S = 5.0
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def _host(address: str) -> str:
    return address.removeprefix("ray://").rpartition(":")[0].strip("[]")


def _check_reachable(address: str) -> None:
    """Refuse at once an address whose host does not answer on its port (``ray.init`` would
    retry for minutes, then exit the process). ``auto`` (the cluster this machine is part
    of) is left to Ray."""
    import socket

    if address == "auto":
        return
    host, port = _host(address), address.rpartition(":")[2]
    if not host or not port.isdigit():
        raise SemgraspError(f"--address {address}: expected host:port or ray://host:port")
    try:
        socket.create_connection((host, int(port)), CONNECT_TIMEOUT_S).close()
    except OSError as error:
        raise SemgraspError(
            f"--address {address}: nothing answers there ({error.strerror or error}); start "
            "the head with `ray start --head` and give its address"
        ) from None


def cluster_cpus(address: str | None) -> int:
    """The CPUs of the cluster (at least 1)."""
    ray = connect(address)
    return max(1, int(ray.cluster_resources().get("CPU", 1)))


class _Worker:
    """One Ray actor: the map's state, the caller's environment, then items one by one."""

    def __init__(
        self,
        function: Callable[[Any], Any],
        state: dict[str, Any],
        environment: dict[str, str],
        folder: str,
    ) -> None:
        from semgrasp.core.parallel import initialise_worker

        os.environ.update(environment)
        if os.path.isdir(folder):
            os.chdir(folder)  # relative paths of the command line mean the same here
        self._function = function
        initialise_worker(state)

    def run(self, item: Any) -> Any:
        return self._function(item)


def ray_map(
    function: Callable[[Any], Any],
    items: list[Any],
    *,
    workers: int,
    state: dict[str, Any],
    address: str | None,
) -> Iterator[Any]:
    """``function(item)`` for every item, in order, on `workers` Ray actors."""
    if not items:
        return iter(())
    ray = connect(address)
    from ray.util import ActorPool

    environment = {key: value for key, value in os.environ.items() if key.startswith("SEMGRASP_")}
    worker = ray.remote(num_cpus=1)(_Worker)
    state_ref = ray.put(state)
    # no more actors than the cluster has CPUs now: one it has no CPU for would never start
    count = max(1, min(workers, len(items), cluster_cpus(address)))
    actors = [worker.remote(function, state_ref, environment, os.getcwd()) for _ in range(count)]
    return _RayResults(ray, actors, ActorPool(actors).map(lambda a, v: a.run.remote(v), items))


class _RayResults:
    """The in-order results of the actors; `close()` (or exhaustion) stops them. The error an
    item raised is raised here as itself; an actor that dies raises `WorkerDied`."""

    def __init__(self, ray: Any, actors: list[Any], results: Iterator[Any]) -> None:
        self._ray, self._actors, self._results = ray, actors, results

    def __iter__(self) -> Iterator[Any]:
        return self

    def __next__(self) -> Any:
        from ray.exceptions import RayActorError, RayTaskError, WorkerCrashedError

        from semgrasp.core.parallel import WorkerDied

        try:
            return next(self._results)
        except RayTaskError as error:
            self.close()
            cause = error.cause if isinstance(error.cause, BaseException) else None
            if isinstance(cause, RayActorError | WorkerCrashedError):
                raise WorkerDied("a Ray worker died before finishing its items") from None
            if cause is None:
                raise SemgraspError(f"a Ray worker failed: {error}") from None
            raise cause from None
        except (RayActorError, WorkerCrashedError):
            self.close()
            raise WorkerDied(
                "a Ray worker died before finishing its items (killed, out of memory, or its "
                "node left the cluster)"
            ) from None
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        for actor in self._actors:
            self._ray.kill(actor)
        self._actors = []
