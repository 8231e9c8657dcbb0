import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from semgrasp.core.atomic import (
    atomic_open,
    atomic_path,
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    remove_stale_temporaries,
)


def test_write_then_read(tmp_path):
    target = tmp_path / "sub" / "a.txt"
    atomic_write_text(target, "héllo")
    assert target.read_text(encoding="utf-8") == "héllo"
    atomic_write_bytes(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"
    atomic_write_json(tmp_path / "r.json", {"name": "ünï"})
    assert json.loads((tmp_path / "r.json").read_text(encoding="utf-8")) == {"name": "ünï"}
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt", "r.json", "sub"]


def test_exception_leaves_no_file(tmp_path):
    target = tmp_path / "out.json"
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write('{"half": ')
        raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_exception_keeps_previous_content(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_open(target) as handle:
        handle.write("new but partial")
        raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_temporary_keeps_suffix_for_format_detection(tmp_path):
    with atomic_path(tmp_path / "image.png") as temporary:
        assert temporary.suffix == ".png"
        assert temporary.parent == tmp_path
        temporary.write_bytes(b"x")
    assert (tmp_path / "image.png").read_bytes() == b"x"


def test_nothing_written_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError), atomic_path(tmp_path / "x.bin"):
        pass
    assert list(tmp_path.iterdir()) == []


def test_killed_writer_leaves_no_target(tmp_path):
    target = tmp_path / "big.bin"
    script = textwrap.dedent(f"""
        import sys, time
        from semgrasp.core.atomic import atomic_open
        with atomic_open({str(target)!r}, "wb") as handle:
            handle.write(b"x" * 1_000_000)
            handle.flush()
            print("writing", flush=True)
            time.sleep(60)
    """)
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "writing"
    os.kill(process.pid, signal.SIGKILL)
    process.wait(timeout=30)
    assert not target.exists()
    leftovers = remove_stale_temporaries(tmp_path)
    assert len(leftovers) == 1 and leftovers[0].name.startswith(".big.tmp-")
    assert list(tmp_path.iterdir()) == []


def test_a_name_near_the_limit_still_gets_a_temporary_name(tmp_path):
    target = tmp_path / ("x" * 235 + ".json")
    atomic_write_text(target, "{}\n")
    assert target.read_text() == "{}\n"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
