"""Every subcommand, given a path that does not exist, a checkpoint that is not one, or a
malformed number: one or two lines on stderr, a non-zero exit, no traceback, nothing left
behind (issue #17). The commands and their required arguments are read from the CLI itself,
so a new command is covered without editing this file."""

from __future__ import annotations

import argparse
import importlib

import pytest

from semgrasp.cli import COMMANDS, main
from semgrasp.commands.arguments import seed_value

# Commands whose only required argument is an output folder: given a new path they do their
# job (synth generates a dataset), which is right, not a mistake.
OUTPUT_ONLY = {"synth"}
CHECKPOINT_OPTIONS = ("--checkpoint", "--grasp", "--seg", "--segmenter", "--grasp-net")


def _parser(command) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=f"semgrasp {command.name}")
    importlib.import_module(command.module).configure(parser)
    return parser


def _required(command, value: str) -> list[str] | None:
    """argv with every required argument: a valid choice where there are choices, `value`
    elsewhere; None for a command with nothing required."""
    argv = command.name.split()
    needed = False
    parser = _parser(command)
    for group in parser._mutually_exclusive_groups:
        if group.required:  # one of them is needed: the first
            needed = True
            argv += [group._group_actions[0].option_strings[0], value]
    for action in parser._actions:
        positional = not action.option_strings
        if isinstance(action, argparse._HelpAction) or action.nargs in ("?", "*"):
            continue
        if not (positional or action.required):
            continue
        needed = True
        given = str(sorted(action.choices)[0]) if action.choices else value
        given = "1" if action.type is int else given  # a required count (augment --copies)
        argv += [given] if positional else [action.option_strings[0], given]
    return argv if needed else None


def command_name(argv: list[str]) -> str:
    """The command's name at the start of `argv` (one word or two)."""
    names = {c.name for c in COMMANDS}
    return " ".join(argv[:2]) if " ".join(argv[:2]) in names else argv[0]


def _run_cleanly(argv: list[str], capsys, tmp_path) -> str:
    before = sorted(tmp_path.rglob("*"))
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's usage error
        code = exit_.code
    captured = capsys.readouterr()
    assert code not in (0, None), (argv, captured.out[-500:])
    assert "Traceback" not in captured.err + captured.out, (argv, captured.err)
    lines = [line for line in captured.err.splitlines() if line.strip()]
    # the error line last (argparse prints its usage first)
    assert lines and lines[-1].startswith(f"semgrasp {command_name(argv)}"), captured.err
    assert "error" in lines[-1], captured.err
    assert sorted(tmp_path.rglob("*")) == before, (argv, "left something behind")
    return captured.err


WITH_INPUTS = [c for c in COMMANDS if c.name not in OUTPUT_ONLY and _required(c, "x")]


@pytest.mark.parametrize("command", WITH_INPUTS, ids=[c.name for c in WITH_INPUTS])
def test_a_path_that_does_not_exist(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _run_cleanly(_required(command, str(tmp_path / "nope" / "missing")), capsys, tmp_path)


TAKES_CHECKPOINTS = [
    (c, option)
    for c in COMMANDS
    for option in CHECKPOINT_OPTIONS
    if any(option in a.option_strings for a in _parser(c)._actions)
]


@pytest.mark.parametrize(
    ("command", "option"),
    TAKES_CHECKPOINTS,
    ids=[f"{c.name} {o}" for c, o in TAKES_CHECKPOINTS],
)
def test_a_file_that_is_not_a_checkpoint(command, option, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fake = tmp_path / "model.pt"
    fake.write_text("these are not the weights you are looking for\n")
    argv = _required(command, str(fake)) or command.name.split()
    if option not in argv:
        argv += [option, str(fake)]
    if command.name in ("sim grasp", "bench trials"):  # a method that uses the model
        from semgrasp.pipelines.methods import METHODS

        name = option[2:].replace("-", "_")
        flag = "--method" if command.name == "sim grasp" else "--methods"
        argv += [flag, next(m for m, spec in METHODS.items() if name in spec.needs)]
    err = _run_cleanly(argv, capsys, tmp_path)
    assert "model.pt" in err or "usage:" in err


INT_OPTIONS = [
    (c, a.option_strings[0])
    for c in COMMANDS
    for a in _parser(c)._actions
    if a.option_strings and a.type in (int, seed_value)
]


@pytest.mark.parametrize(
    ("command", "option"), INT_OPTIONS, ids=[f"{c.name} {o}" for c, o in INT_OPTIONS]
)
def test_a_malformed_number(command, option, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = _required(command, str(tmp_path / "nope")) or command.name.split()
    err = _run_cleanly([*argv, option, "twelve"], capsys, tmp_path)
    assert f"argument {option}" in err
    assert "invalid int value" in err or "expected a whole number from 0" in err
