"""JSON result records: every command that measures something writes one; reports read them.

A record is a JSON object with at least ``kind`` (what produced it, e.g. ``"doctor"``,
``"bench.convert"``), ``schema`` (the record layout version), ``semgrasp`` (the toolkit
version), ``created`` (UTC, ISO 8601) and ``host`` (platform facts). The command adds its own
fields: what was run, on what data and split, and the numbers.

`read_record(path)` is how every reader gets one back (``semgrasp report``, ``semgrasp score``,
``sim merge``): it refuses, as a `DataError` naming the file, anything that is not a record
this toolkit could have written — a file over `MAX_RECORD_BYTES`, bytes that are not UTF-8,
text that is not JSON, arrays / objects nested deeper than `MAX_RECORD_DEPTH`, a number JSON
reads as infinite (``1e999``, ``Infinity``, an integer beyond the float range), a string
that is not valid Unicode (a lone ``\\ud800`` escape), and a document that is not an object
with a string ``kind``. NaN stays: records use it for "no value".
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import sys
from pathlib import Path
from typing import Any

from semgrasp import __version__
from semgrasp.core.atomic import atomic_write_json
from semgrasp.core.errors import DataError

SCHEMA_VERSION = 1
MAX_RECORD_BYTES = 64 * 1024 * 1024  # the largest record read_record accepts (64 MiB)
MAX_RECORD_DEPTH = 64  # arrays / objects inside one another (the records written: 5 at most)
_FLOAT_MAX = sys.float_info.max


def host_facts() -> dict[str, Any]:
    """Platform facts that say where a number was measured (no heavy imports)."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "executable": sys.executable,
    }


def device_facts(device: Any) -> dict[str, Any]:
    """Where a command ran its networks: the torch device (``cpu``, ``cuda:0``), its name
    (the GPU model, else the CPU architecture) and torch's thread count. Imports torch."""
    import torch

    where = torch.device(device)
    return {
        "device": str(where),
        "device_name": torch.cuda.get_device_name(where)
        if where.type == "cuda"
        else platform.processor() or platform.machine(),
        "threads": torch.get_num_threads(),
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


def read_record(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The record in `path`, checked as the module docstring says; DataError otherwise."""
    path = Path(path)
    if not path.is_file():
        raise DataError(path, None, "not a regular file" if path.exists() else "record not found")
    try:
        with path.open("rb") as handle:
            data = handle.read(MAX_RECORD_BYTES + 1)
    except OSError as error:
        raise DataError(path, None, f"not readable ({error.strerror or error})") from None
    if len(data) > MAX_RECORD_BYTES:
        limit = MAX_RECORD_BYTES // 2**20
        raise DataError(path, None, f"larger than {limit} MiB, the limit for a record")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        byte = data[error.start]
        reason = f"not UTF-8 text (byte 0x{byte:02x} at offset {error.start})"
        raise DataError(path, None, reason) from None
    try:
        document = json.loads(text)
    except RecursionError:
        raise DataError(path, None, _TOO_DEEP) from None
    except ValueError as error:
        raise DataError(path, None, f"not a readable JSON record ({error})") from None
    if not isinstance(document, dict) or not isinstance(document.get("kind"), str):
        raise DataError(path, None, "not a semgrasp record (no 'kind')")
    _check_values(document, path)
    return document


_TOO_DEEP = f"nested too deeply (more than {MAX_RECORD_DEPTH} levels of arrays / objects)"
_NOT_FINITE = "a number beyond the float range (1e999, Infinity): not a finite number"
_NOT_UNICODE = "a string with a lone surrogate (\\ud800 … \\udfff): not valid Unicode"


def _check_values(document: dict[str, Any], path: Path) -> None:
    """DataError(path, field) for the first value `read_record` refuses (iterative: a deep
    document cannot exhaust the stack)."""
    stack: list[tuple[dict | list, tuple, int]] = [(document, (), 1)]
    while stack:
        container, trail, depth = stack.pop()
        if depth > MAX_RECORD_DEPTH:
            raise DataError(path, None, _TOO_DEEP)
        pairs = container.items() if isinstance(container, dict) else enumerate(container)
        for key, value in pairs:
            if isinstance(value, (dict, list)):
                stack.append((value, (trail, key), depth + 1))
                reason = _refused(key)
            else:
                reason = _refused(key) or _refused(value)
            if reason:
                raise DataError(path, _dotted((trail, key)), reason)


def _refused(value: Any) -> str | None:
    """Why `read_record` refuses a key or a scalar value; None when it does not."""
    if isinstance(value, float):
        return _NOT_FINITE if math.isinf(value) else None
    if isinstance(value, int):
        return _NOT_FINITE if abs(value) > _FLOAT_MAX else None
    if isinstance(value, str) and not value.isascii():
        try:
            value.encode("utf-8")
        except UnicodeEncodeError:
            return _NOT_UNICODE
    return None


def _dotted(trail: tuple) -> str:
    """``((((), "a"), 0), "b")`` → ``"a.0.b"`` (a lone surrogate in a key as ``\\udc00``)."""
    keys = []
    while trail:
        trail, key = trail
        keys.append(str(key).encode("utf-8", "backslashreplace").decode("utf-8"))
    return ".".join(reversed(keys))
