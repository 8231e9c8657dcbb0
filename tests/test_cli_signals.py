"""A command stopped by a signal takes its workers with it and leaves a run to resume."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = [pytest.mark.sim, pytest.mark.slow]

SEMGRASP = [sys.executable, "-c", "import sys; from semgrasp.cli import main; sys.exit(main())"]


def _alive(pid: str) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("number", [signal.SIGTERM, signal.SIGKILL], ids=["TERM", "KILL"])
def test_a_signal_to_the_command_alone_ends_its_workers(tmp_path, number):
    """What `timeout` and supervisors send goes to the main process only: its workers used to
    live on (parent 1), holding the folder's lock, and --resume was refused."""
    out = tmp_path / "out"
    argv = ["synth", str(out), "--preset", "demo", "--scenes", "40", "--workers", "2", "--quiet"]
    process = subprocess.Popen([*SEMGRASP, *argv], stderr=subprocess.PIPE, text=True)
    parts = out / ".semgrasp-synth" / "parts"
    deadline = time.monotonic() + 120
    while not (parts.is_dir() and any(parts.iterdir())):
        assert time.monotonic() < deadline and process.poll() is None, "no scene was made"
        time.sleep(0.1)
    workers = subprocess.run(
        ["pgrep", "-P", str(process.pid)], capture_output=True, text=True
    ).stdout.split()
    assert workers
    os.kill(process.pid, number)
    code = process.wait(60)
    if number == signal.SIGTERM:
        assert code == 128 + number and "terminated (signal 15)" in process.stderr.read()
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)
    again = subprocess.run([*SEMGRASP, *argv, "--resume"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert "scenes kept from the interrupted run" in " ".join(again.stdout.split())
