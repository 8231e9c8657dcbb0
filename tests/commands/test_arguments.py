import subprocess
import sys

import pytest

from semgrasp.commands.arguments import parse_size
from semgrasp.core.errors import SemgraspError


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("512", (512, 512)),
        ("640x480", (480, 640)),
        ("160X120", (120, 160)),
        (" 96 x 96 ", (96, 96)),
    ],
)
def test_sizes_are_n_or_w_by_h(text, expected):
    assert parse_size(text) == expected


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("160x", "expected N or WxH"),
        ("x120", "expected N or WxH"),
        ("-5", "expected N or WxH"),
        ("12.5", "expected N or WxH"),
        ("0", "at least 16"),
        ("160x0", "at least 16"),
        ("", "expected N or WxH"),
    ],
)
def test_malformed_sizes_name_the_flag(text, reason):
    with pytest.raises(SemgraspError, match=reason) as info:
        parse_size(text, flag="--seg-size")
    assert str(info.value).startswith(f"--seg-size {text}")


def test_a_square_input_refuses_two_sides():
    assert parse_size("96x96", square=True) == (96, 96)
    with pytest.raises(SemgraspError, match="square"):
        parse_size("96x64", square=True)


def test_synth_no_longer_reads_160x_as_160x160(tmp_path, capsys):
    from semgrasp.cli import main

    assert main(["synth", str(tmp_path / "out"), "--size", "160x", "--scenes", "1"]) != 0
    assert "--size 160x: expected N or WxH" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_every_command_defaults_device_to_auto():
    """`--device` means the same everywhere: ``auto`` unless given (training takes its
    recipe's, whose default is ``auto`` too)."""
    import argparse
    import importlib

    from semgrasp.cli import COMMANDS
    from semgrasp.training.engine import TRAIN_DEFAULTS

    assert TRAIN_DEFAULTS["device"] == "auto"
    seen = []
    for command in COMMANDS:
        parser = argparse.ArgumentParser()
        importlib.import_module(command.module).configure(parser)
        for action in parser._actions:
            if "--device" in action.option_strings:
                seen.append(command.name)
                expected = None if command.name.startswith("train") else "auto"
                assert action.default == expected, command.name
    assert len(seen) >= 10


def test_scene_presets_are_named_alike():
    """`synth --preset` and `sim grasp --preset` offer the same names."""
    from semgrasp.commands.sim_grasp import PRESETS as GRASP_NAMES
    from semgrasp.commands.synth import PRESET_NAMES
    from semgrasp.sim.grasp_trials import PRESETS as TRIAL_PRESETS
    from semgrasp.sim.grasp_trials import trial_layout
    from semgrasp.sim.synth import PRESETS

    assert set(PRESET_NAMES) == set(PRESETS) == set(TRIAL_PRESETS) == set(GRASP_NAMES)
    assert [trial_layout("demo", i)[0] for i in range(3)] == ["dense", "discrete", "dense"]


def test_no_progress_bar_and_no_rich_import_when_stderr_is_not_a_terminal():
    """Logs get the summary line instead; rich (~50 ms to import) stays out of start-up."""
    code = (
        "import sys\n"
        "from semgrasp.commands.arguments import progress_bar\n"
        "with progress_bar('x') as progress:\n"
        "    progress(1, 2)\n"
        "print('rich' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False" and done.stderr == ""
