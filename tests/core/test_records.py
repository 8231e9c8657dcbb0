"""`read_record`: every file a reader is given is a checked record or a DataError naming it."""

from __future__ import annotations

import json
import math

import pytest

from semgrasp.core import records
from semgrasp.core.errors import DataError
from semgrasp.core.records import MAX_RECORD_DEPTH, make_record, read_record, write_record

DEEP_ARRAY = '{"kind": "x", "a": ' + "[" * 100_000 + "]" * 100_000 + "}"
DEEP_OBJECT = '{"kind": "x", "a": ' + '{"a": ' * 100_000 + "1" + "}" * 100_000 + "}"
JUST_TOO_DEEP = '{"kind": "x", "a": ' + "[" * MAX_RECORD_DEPTH + "]" * MAX_RECORD_DEPTH + "}"


def test_a_written_record_reads_back(tmp_path):
    record = make_record("eval.seg", miou=0.5, precision=math.nan, per_class=[{"name": "cup"}])
    path = write_record(tmp_path / "r.json", record)
    read = read_record(path)
    assert read["miou"] == 0.5 and math.isnan(read["precision"])  # NaN: "no value"
    assert read["per_class"] == [{"name": "cup"}]


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        (DEEP_ARRAY, None, "nested too deeply"),
        (DEEP_OBJECT, None, "nested too deeply"),
        (JUST_TOO_DEEP, None, "nested too deeply"),
        ('{"kind": "x", "m": {"miou": 1e999}}', "m.miou", "not a finite number"),
        ('{"kind": "x", "m": [0, -Infinity]}', "m.1", "not a finite number"),
        ('{"kind": "x", "n": ' + "9" * 400 + "}", "n", "not a finite number"),
        ('{"kind": "x", "n": ' + "9" * 5000 + "}", None, "not a readable JSON record"),
        ('{"kind": "x", "name": "\\ud800"}', "name", "not valid Unicode"),
        ('{"kind": "x", "\\udc00": 1}', "\\udc00", "not valid Unicode"),
        ('{"kind": "x", ', None, "not a readable JSON record"),
        ("[1, 2]", None, "not a semgrasp record (no 'kind')"),
        ('{"schema": 1}', None, "not a semgrasp record (no 'kind')"),
        ('{"kind": ["eval.seg"]}', None, "not a semgrasp record (no 'kind')"),
    ],
)
def test_hostile_text_is_a_data_error_naming_the_file(tmp_path, text, field, reason):
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DataError) as error:
        read_record(path)
    assert error.value.file == str(path) and error.value.field == field
    assert reason in error.value.reason


def test_nesting_up_to_the_limit_is_read(tmp_path):
    depth = MAX_RECORD_DEPTH - 1  # inside the record object itself
    path = tmp_path / "deep.json"
    path.write_text('{"kind": "x", "a": ' + "[" * depth + "]" * depth + "}")
    assert read_record(path)["kind"] == "x"


def test_bytes_that_are_not_utf8(tmp_path):
    path = tmp_path / "latin1.json"
    path.write_bytes(b'{"kind": "eval.seg", "model": "caf\xe9"}')
    with pytest.raises(DataError, match=r"not UTF-8 text \(byte 0xe9 at offset 34\)"):
        read_record(path)


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path, monkeypatch):
    monkeypatch.setattr(records, "MAX_RECORD_BYTES", 2**20)
    path = tmp_path / "big.json"
    path.write_text(json.dumps({"kind": "x", "pad": "x" * 2**20}))
    with pytest.raises(DataError, match="larger than 1 MiB, the limit for a record"):
        read_record(path)


def test_what_is_not_a_file(tmp_path):
    with pytest.raises(DataError, match="record not found"):
        read_record(tmp_path / "absent.json")
    with pytest.raises(DataError, match="not a regular file"):
        read_record(tmp_path)
