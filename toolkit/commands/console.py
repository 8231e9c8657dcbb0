"""The commands' rich console: what it is given to print is `semgrasp.core.terminal.shown`."""

from __future__ import annotations

from rich.console import Console
from rich.segment import Segment

from semgrasp.core.terminal import shown


class SafeConsole(Console):
    """A rich console whose text is `shown`: its own styles and cursor controls pass, what
    it was given to print cannot act on the terminal."""

    def _render_buffer(self, buffer) -> str:  # rich's one place that joins segments to text
        return super()._render_buffer(
            segment if segment.control else Segment(shown(segment.text), *segment[1:])
            for segment in buffer
        )
