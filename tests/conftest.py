"""Shared test helpers: where the real-data fixtures are, and the fuzzing budget."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_FIXTURES = REPO.parent / "shared" / "fixtures"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--fuzz-examples",
        type=int,
        default=30,
        metavar="N",
        help="hypothesis examples per fuzzed reader (tests marked 'fuzz'; default 30). "
        "Inputs are derandomized unless --hypothesis-seed is given.",
    )


@pytest.fixture
def shared_fixtures() -> Path:
    """`../shared/fixtures` (real files from public datasets); skips where it is absent."""
    if not SHARED_FIXTURES.is_dir():
        pytest.skip(f"{SHARED_FIXTURES} not present (it is in CI; a user's clone may lack it)")
    return SHARED_FIXTURES


@pytest.fixture
def fuzz_settings(request: pytest.FixtureRequest) -> Any:
    """Hypothesis settings of the fuzz tests: ``--fuzz-examples`` examples, no deadline, no
    example database, the same inputs every run unless ``--hypothesis-seed`` is given."""
    from hypothesis import HealthCheck, settings

    seed = request.config.getoption("hypothesis_seed", default=None)
    return settings(
        max_examples=request.config.getoption("fuzz_examples"),
        deadline=None,
        derandomize=seed is None,
        database=None,
        print_blob=True,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.data_too_large,
            HealthCheck.filter_too_much,
            HealthCheck.large_base_example,
        ],
    )


@pytest.fixture(scope="module")
def local_ray():
    """The private Ray instance ``--backend ray`` starts without an address (this machine,
    loopback only, its CPUs), for one test module, stopped at its end so that later tests see
    a process without Ray's threads. A process connected to Ray must not fork."""
    ray = pytest.importorskip("ray", reason="Ray is the cluster extra (make setup installs it)")
    from semgrasp.core.ray_backend import connect

    connect(None)
    yield ray
    ray.shutdown()
