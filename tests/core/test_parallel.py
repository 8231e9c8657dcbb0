"""The worker count ``auto`` resolves to: the usable cores, capped by items and memory."""

from __future__ import annotations

import pytest

from semgrasp.core import parallel


@pytest.mark.parametrize(
    ("cores", "memory_gib", "items", "expected"),
    [
        (2, 24, 120, 2),  # this machine: both cores
        (16, 24, 120, 15),  # 8 items per worker at least
        (16, 24, 5, 1),  # too few items to share
        (16, 1, 1000, 1),  # 768 MiB a worker: one fits in 1 GiB
        (4, None, 1000, 4),  # memory unknown: the cores decide
    ],
)
def test_auto_is_the_cores_capped_by_items_and_memory(
    monkeypatch, cores, memory_gib, items, expected
):
    monkeypatch.setattr(parallel, "usable_cores", lambda: cores)
    monkeypatch.setattr(parallel, "fork_is_safe", lambda: True)
    memory = None if memory_gib is None else memory_gib * 2**30
    monkeypatch.setattr(parallel, "available_memory", lambda: memory)
    assert parallel.resolve_workers("auto", items) == expected
    assert parallel.resolve_workers(3, items) == min(3, items)  # as given, not past the items


def test_a_number_of_workers_is_capped_by_the_items_and_the_cores(monkeypatch):
    """`--workers 10000` on 3 items started a process per worker."""
    monkeypatch.setattr(parallel, "usable_cores", lambda: 2)
    assert parallel.resolve_workers(10000, 3) == 3
    assert parallel.resolve_workers(10000, 10**6) == 2 * parallel.OVERSUBSCRIPTION
    assert parallel.resolve_workers(5, 10**6) == 5  # oversubscribed, as asked
    assert parallel.resolve_workers(10000, 0) == 1


def test_the_machine_reports_its_cores_and_memory():
    assert parallel.usable_cores() >= 1
    memory = parallel.available_memory()
    assert memory is None or memory > 0


def test_auto_stays_in_process_where_a_fork_is_not_safe(monkeypatch):
    """After torch (its OpenMP pool) or with other threads running, forked workers can
    deadlock: ``auto`` then converts in this process; spawned workers are always safe."""
    monkeypatch.setattr(parallel, "usable_cores", lambda: 4)
    monkeypatch.setattr(parallel, "available_memory", lambda: 2**40)
    monkeypatch.setattr(parallel, "fork_is_safe", lambda: False)
    assert parallel.resolve_workers("auto", 1000) == 1
    assert parallel.resolve_workers("auto", 1000, spawn=True) == 4
    assert parallel.resolve_workers(2, 1000) == 2  # asked for: as asked


def _pid(_item):
    import os

    return os.getpid()


def test_fresh_work_runs_in_a_spawned_process_even_with_one_worker(monkeypatch):
    import os
    from pathlib import Path

    # the spawned worker imports this module (tests.core.test_parallel) to find `_pid`
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[2]))

    kept = list(parallel.parallel_map(_pid, [0, 1], workers=1, state={}, spawn=True))
    assert kept == [os.getpid()] * 2  # one worker: this process
    fresh = list(parallel.parallel_map(_pid, [0, 1], workers=1, state={}, spawn=True, fresh=True))
    assert len(set(fresh)) == 1 and fresh[0] != os.getpid()
