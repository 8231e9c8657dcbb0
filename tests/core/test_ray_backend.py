"""`parallel_map` on Ray: the same results in the same order as local workers, errors raised
as themselves, a dead worker reported, and clear errors where Ray is missing or unreachable.

The Ray instance is the private one `--backend ray` starts without an address (this machine,
loopback only, its 2 CPUs: the `local_ray` fixture of tests/conftest.py), stopped at the end
of the module.
"""

from __future__ import annotations

import operator
import sys

import pytest

from semgrasp.core.errors import SemgraspError
from semgrasp.core.parallel import Backend, WorkerDied, parallel_map, resolve_workers

RAY = Backend("ray")


def test_results_come_back_in_item_order_as_from_local_workers(local_ray):
    items = list(range(-30, 30))
    expected = [-item for item in items]  # (a process connected to Ray must not fork)
    assert list(parallel_map(operator.neg, items, workers=2, state={}, backend=RAY)) == expected


def test_every_worker_gets_the_state_and_the_environment(local_ray, monkeypatch, tmp_path):
    """A worker sees the map's state, the caller's SEMGRASP_* variables (the ledgers of the
    output folders being written) and its working directory."""
    from semgrasp.core.parallel import worker_state
    from semgrasp.core.ray_backend import _Worker

    monkeypatch.setenv("SEMGRASP_TEST_VARIABLE", "seen")
    monkeypatch.chdir(tmp_path)
    probe = local_ray.remote(num_cpus=1)(_Worker).remote(
        _probe, {"answer": 42}, {"SEMGRASP_TEST_VARIABLE": "seen"}, str(tmp_path)
    )
    answer, variable, folder = local_ray.get(probe.run.remote(None))
    assert (answer, variable, folder) == (42, "seen", str(tmp_path))
    local_ray.kill(probe)
    assert worker_state() is not None


def _probe(_item):
    import os

    from semgrasp.core.parallel import worker_state

    return worker_state()["answer"], os.environ.get("SEMGRASP_TEST_VARIABLE"), os.getcwd()


def test_an_error_of_an_item_is_raised_as_itself(local_ray):
    from semgrasp.sim.trial_runner import parse_shard

    results = parallel_map(parse_shard, ["0/2", "1/2", "x/y"], workers=2, state={}, backend=RAY)
    assert next(results) == (0, 2)
    with pytest.raises(SemgraspError, match="--shard: expected i/n"):
        list(results)


def test_a_worker_that_dies_is_reported_not_waited_for(local_ray):
    import os

    with pytest.raises(WorkerDied):
        list(parallel_map(os._exit, [3, 4], workers=1, state={}, backend=RAY))
    # the instance still serves the next map
    assert list(parallel_map(abs, [-1], workers=1, state={}, backend=RAY)) == [1]


def test_no_items_start_no_actor(local_ray):
    assert list(parallel_map(abs, [], workers=2, state={}, backend=RAY)) == []


def test_more_workers_than_cpus_start_only_as_many_as_can_run(local_ray):
    """An actor the cluster has no CPU for would never start (and its items never finish)."""
    assert list(parallel_map(abs, [-1, -2, -3], workers=5, state={}, backend=RAY)) == [1, 2, 3]


def test_auto_is_the_clusters_cpus_capped_by_the_items(local_ray):
    cpus = int(local_ray.cluster_resources()["CPU"])
    assert resolve_workers("auto", 1000, backend=RAY) == cpus
    assert resolve_workers("auto", 4, backend=RAY) == 1  # fewer than 8 items a worker
    assert resolve_workers(3, 4, backend=RAY) == 3


def test_without_ray_installed_the_error_says_what_to_install(monkeypatch):
    from semgrasp.core.ray_backend import connect

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    with pytest.raises(SemgraspError, match=r"semgrasp\[cluster\]"):
        connect(None)


@pytest.mark.parametrize(
    ("address", "message"),
    [
        ("127.0.0.1:9", "nothing answers there"),  # nothing listens on the discard port
        ("ray://127.0.0.1:9", "nothing answers there"),
        ("headnode", "expected host:port"),
    ],
)
def test_an_unreachable_or_malformed_address_is_one_clear_error(address, message):
    pytest.importorskip("ray", reason="Ray is the cluster extra (make setup installs it)")
    from semgrasp.core.ray_backend import connect

    with pytest.raises(SemgraspError, match=message):
        connect(address)
