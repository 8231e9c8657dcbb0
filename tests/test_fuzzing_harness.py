"""The fuzzing harness (tests/helpers/fuzzing.py) turns every forbidden outcome into a failure."""

from __future__ import annotations

import os
import re
import time

import pytest

from semgrasp.core.errors import DataError
from tests.helpers.fuzzing import FuzzFailure, Limits, run_forked

pytestmark = pytest.mark.fuzz

LIMITS = Limits(memory=256 << 20, seconds=2.0)


def allocate() -> None:
    bytearray(1 << 30)


def data_error() -> None:
    raise DataError("f.json", "shapes", "bad")


@pytest.mark.parametrize(
    ("function", "cause"),
    [
        (data_error, "DataError at ?"),  # run_forked reports every exception; checks allow some
        (allocate, "MemoryError at ?"),
        (os.abort, "killed by SIGABRT"),
        (lambda: time.sleep(30), "hang (over 2 s)"),
        (lambda: os._exit(3), "child exited with status 3"),
    ],
)
def test_forbidden_outcomes_fail_with_their_cause(function, cause, tmp_path):
    with pytest.raises(FuzzFailure, match="^" + re.escape(cause)):
        run_forked(function, LIMITS, tmp_path)


def test_a_clean_run_passes(tmp_path):
    run_forked(lambda: None, LIMITS, tmp_path)
