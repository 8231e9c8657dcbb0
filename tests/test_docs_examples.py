"""Every `semgrasp …` example in the docs' code blocks is a command line the CLI accepts: the
command exists and every option, choice and number parses (issue #17). This does not run
them (most need trained models or data); it stops a doc from showing a command or an option
that was renamed or removed. Synopsis lines (``[--opt]``, ``a|b``, ``...``, ``$var``) are
templates, not examples, and are skipped, like ``semgrasp --help``."""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import re
import shlex
from pathlib import Path

import pytest

from semgrasp.cli import COMMANDS

REPO = Path(__file__).resolve().parents[1]
DOCS = sorted((REPO / "docs").glob("*.md")) + [REPO / "README.md"]
_BLOCK = re.compile(r"```[a-z]*\n(.*?)```", re.S)
_SYNOPSIS = re.compile(r"\[-|\w\|\w|\.\.\.|…|\$|`")


def examples() -> list[tuple[str, str]]:
    """(doc name, command line after ``semgrasp``) for every example in a code block."""
    found = []
    for doc in DOCS:
        for block in _BLOCK.findall(doc.read_text(encoding="utf-8")):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.strip().removeprefix("$ ")
                match = re.search(r"(?:^|[\s/])semgrasp\s+(.+)$", line)
                if line.startswith("#") or match is None:
                    continue
                command = re.split(r"\s+#\s", match.group(1))[0]
                command = re.split(r"\s(?:\||&&|>|2>)\s", command)[0].strip()
                if not _SYNOPSIS.search(command) and not command.startswith("-"):
                    found.append((doc.name, command))
    return found


EXAMPLES = examples()
BY_NAME = {command.name: command for command in COMMANDS}


def test_the_docs_hold_examples():
    assert len(EXAMPLES) >= 80


@pytest.mark.parametrize(("doc", "line"), EXAMPLES, ids=[f"{d}: {c[:60]}" for d, c in EXAMPLES])
def test_a_docs_example_parses(doc, line):
    argv = shlex.split(line)
    name = " ".join(argv[:2]) if " ".join(argv[:2]) in BY_NAME else argv[0]
    assert name in BY_NAME, f"{doc}: `semgrasp {line}`: no command {name!r}"
    parser = argparse.ArgumentParser(prog=f"semgrasp {name}", exit_on_error=False)
    importlib.import_module(BY_NAME[name].module).configure(parser)
    errors = io.StringIO()
    try:
        with contextlib.redirect_stderr(errors):
            parser.parse_args(argv[len(name.split()) :])
    except (argparse.ArgumentError, SystemExit) as error:
        pytest.fail(f"{doc}: `semgrasp {line}` does not parse: {error} {errors.getvalue()}")


# Sections of commands.md whose chain runs in a minute or two on a CPU, verbatim. The others
# need trained models (minutes of training each) and are parsed above; the demo runs them.
RUNNABLE = ("Installation and data", "The model zoo (zoo.md)")


def section_commands(title: str) -> list[str]:
    """The command lines (after ``semgrasp``) of the first code block under ``## title`` in
    docs/commands.md, comments dropped."""
    text = (REPO / "docs" / "commands.md").read_text(encoding="utf-8")
    section = text.split(f"## {title}\n", 1)[1]
    block = _BLOCK.search(section).group(1).replace("\\\n", " ")
    lines = [re.split(r"\s+#\s", line)[0].strip() for line in block.splitlines()]
    return [line.removeprefix("semgrasp ") for line in lines if line.startswith("semgrasp ")]


@pytest.mark.slow
@pytest.mark.sim
def test_the_first_worked_examples_run_verbatim(tmp_path, monkeypatch, capsys, shared_fixtures):
    # `shared_fixtures`: the section converts and benchmarks ../shared's LabelMe fixtures
    from semgrasp.cli import main

    monkeypatch.chdir(tmp_path)
    ran = 0
    for title in RUNNABLE:
        for line in section_commands(title):
            code = main(shlex.split(line))
            capsys.readouterr()
            assert code == 0, f"commands.md, {title}: `semgrasp {line}` exited {code}"
            ran += 1
    assert ran >= 14
