import subprocess
import sys
import textwrap

import pytest

from semgrasp import __version__
from semgrasp.cli import COMMANDS, main


def test_help_lists_commands(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    assert "doctor" in out and "usage: semgrasp" in out


def test_no_arguments_prints_help(capsys):
    with pytest.raises(SystemExit):
        main([])
    assert "usage: semgrasp" in capsys.readouterr().out


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.strip() == f"semgrasp {__version__}"


def test_unknown_command_is_an_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["no-such-command"])
    assert info.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_every_command_module_has_configure_and_run():
    import importlib

    for command in COMMANDS:
        module = importlib.import_module(command.module)
        assert callable(module.configure) and callable(module.run), command.name


def test_help_works_without_torch_or_sapien():
    # `None` in sys.modules makes `import torch` fail, as a broken install would.
    script = textwrap.dedent("""
        import sys
        for name in ("torch", "torchvision", "sapien", "cv2", "numpy", "timm"):
            sys.modules[name] = None
        from semgrasp.cli import main
        try:
            main(["--help"])
        except SystemExit as stop:
            assert stop.code == 0
        try:
            main(["doctor", "--help"])
        except SystemExit as stop:
            assert stop.code == 0
    """)
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    assert "doctor" in result.stdout and "--no-render" in result.stdout


def test_help_imports_nothing_heavy():
    script = (
        "import sys; from semgrasp.cli import main\n"
        "try: main(['--help'])\nexcept SystemExit: pass\n"
        "heavy = [m for m in ('torch', 'numpy', 'sapien', 'cv2', 'PIL') if m in sys.modules]\n"
        "print('HEAVY', heavy)"
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60
    )
    assert "HEAVY []" in result.stdout, result.stdout + result.stderr


def test_console_script_runs():
    from pathlib import Path

    script = Path(sys.executable).with_name("semgrasp")
    result = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and result.stdout.strip() == f"semgrasp {__version__}"
