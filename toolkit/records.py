"""JSON result records: every command that measures something writes one; reports read them.

A record is a JSON object with at least ``kind`` (what produced it, e.g. ``"doctor"``,
``"bench.convert"``), ``schema`` (the record layout version), ``semgrasp`` (the toolkit
version), ``created`` (UTC, ISO 8601) and ``host`` (platform facts). The command adds its own
fields: what was run, on what data and split, and the numbers.
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import sys
from pathlib import Path
from typing import Any

from semgrasp import __version__
from semgrasp.atomic import atomic_write_json

SCHEMA_VERSION = 1


def host_facts() -> dict[str, Any]:
    """Platform facts that say where a number was measured (no heavy imports)."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "executable": sys.executable,
    }


def make_record(kind: str, **fields: Any) -> dict[str, Any]:
    record: dict[str, Any] = {
        "kind": kind,
        "schema": SCHEMA_VERSION,
        "semgrasp": __version__,
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "host": host_facts(),
    }
    record.update(fields)
    return record


def write_record(path: str | os.PathLike[str], record: dict[str, Any]) -> Path:
    """Write `record` atomically as pretty JSON; returns the path."""
    target = Path(path)
    atomic_write_json(target, record)
    return target
