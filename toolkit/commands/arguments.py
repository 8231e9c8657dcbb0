"""Argument parsing and progress display shared by the command modules."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from semgrasp.errors import SemgraspError


def parse_size(text: str) -> tuple[int, int]:
    """``512`` or ``640x480`` (W×H, as on every semgrasp command line) → (height, width)."""
    width, _, height = text.lower().partition("x")
    try:
        w, h = int(width), int(height or width)
    except ValueError:
        raise SemgraspError(f"--size: expected N or WxH, got {text!r}") from None
    if w < 16 or h < 16:
        raise SemgraspError(f"--size: at least 16 pixels a side, got {text!r}")
    return h, w


@contextlib.contextmanager
def progress_bar(description: str, *, quiet: bool = False) -> Iterator[Callable[[int, int], None]]:
    """A rich progress bar on stderr; yields ``progress(done, total)`` to call as work ends."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    bar = Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=quiet,
    )
    task = bar.add_task(description, total=None)

    def progress(done: int, total: int) -> None:
        if not bar.live.is_started and not quiet:
            bar.start()
        bar.update(task, completed=done, total=total)

    try:
        yield progress
    finally:
        bar.stop()
