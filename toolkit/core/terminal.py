"""What semgrasp prints is shown, never obeyed: control characters from data escaped.

A label, class name or manifest field can hold escape sequences (``ESC [ 31 m`` colours,
``ESC ] 0 ; title BEL`` sets a window title, a carriage return overwrites a line) or Unicode
direction overrides that reorder what a reader sees. Printed as they are, the terminal acts
on them. `shown` writes each such character as its Python escape (``\\x1b``, ``\\u202e``);
`TerminalStream` does it for everything written to standard output and error while a
command runs (`semgrasp.cli.main`), and `semgrasp.commands.console.SafeConsole` for rich's
output, whose own styling sequences pass (they are not in the text it is given). No rich
here: every command's start imports this module.
"""

from __future__ import annotations

import re
from typing import Any

from semgrasp.core.errors import printable

# C0 controls but tab and newline, DEL, C1 controls, and the bidirectional overrides/isolates
_UNSAFE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def shown(text: str) -> str:
    """`text` as it may be printed: what cannot be encoded replaced (`printable`), every
    control character but tab and newline, and every direction override, escaped."""
    return _UNSAFE.sub(
        lambda m: m.group().encode("unicode_escape").decode("ascii"), printable(text)
    )


class TerminalStream:
    """A text stream that passes `shown` text to `stream`. rich writes to `stream` itself
    (``rich_proxied_file``), through `SafeConsole`."""

    def __init__(self, stream: Any) -> None:
        self.rich_proxied_file = stream

    def write(self, text: str) -> int:
        self.rich_proxied_file.write(shown(text))
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.rich_proxied_file, name)
