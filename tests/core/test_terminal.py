"""Text from data is shown on the terminal, never obeyed: control characters escaped."""

import io
import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.cli import main
from semgrasp.commands.console import SafeConsole
from semgrasp.core.terminal import TerminalStream, shown

TITLE = "\x1b]0;pwned\x07"  # sets the terminal window's title
RED = "\x1b[31m"


def test_shown_escapes_controls_and_direction_overrides_but_tab_and_newline():
    assert shown(f"cup{TITLE}{RED}") == "cup\\x1b]0;pwned\\x07\\x1b[31m"
    assert shown("a\rb\x00c\x7f\x9b\u202ed") == "a\\rb\\x00c\\x7f\\x9b\\u202ed"
    assert shown("tab\tand\nnewline, ümlaut, 杯") == "tab\tand\nnewline, ümlaut, 杯"
    assert shown("bad \udcff name") == "bad \ufffd name"  # not UTF-8: replaced (printable)


def test_a_stream_shows_what_is_written_and_rich_keeps_its_own_styles():
    target = io.StringIO()
    stream = TerminalStream(target)
    stream.write(f"label {TITLE}\n")
    assert target.getvalue() == "label \\x1b]0;pwned\\x07\n"
    console = SafeConsole(file=io.StringIO(), force_terminal=True, color_system="standard")
    console.print(f"[bold]ok[/bold] {RED}x", highlight=False)
    printed = console.file.getvalue()
    assert "\x1b[1mok" in printed  # rich's own bold
    assert "\\x1b[31mx" in printed and RED not in printed


@pytest.mark.parametrize("command", ["stats", "convert"])
def test_a_hostile_label_reaches_the_terminal_escaped(tmp_path, capsys, command):
    folder = tmp_path / "labelme"
    folder.mkdir()
    Image.fromarray(np.zeros((20, 30, 3), np.uint8)).save(folder / "a.png")
    label = f"cup{TITLE}{RED}"
    shape = {"label": label, "points": [[2, 2], [10, 2], [10, 10], [2, 10]]}
    document = {"imagePath": "a.png", "imageHeight": 20, "imageWidth": 30, "imageData": None}
    document.update(version="5.0.1", flags={}, shapes=[{**shape, "shape_type": "polygon"}])
    (folder / "a.json").write_text(json.dumps(document))
    argv = {
        "stats": ["stats", str(folder), "--format", "labelme"],
        "convert": [
            "convert",
            "--from",
            "labelme",
            "--to",
            "voc",
            str(folder),
            str(tmp_path / "v"),
        ],
    }[command]
    assert main(argv) == 0
    printed = capsys.readouterr()
    both = printed.out + printed.err
    assert "\x1b" not in both and "cup\\x1b]0;pwned" in both


def test_the_report_escapes_controls_in_the_text_it_takes_from_records():
    from semgrasp.eval.report_writer import _md_escape

    assert _md_escape(f"method {TITLE}|x") == "method \\x1b\\]0;pwned\\x07\\|x"
