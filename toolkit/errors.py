"""Error types that say which file, which field and why."""

from __future__ import annotations

from os import PathLike


class SemgraspError(Exception):
    """Base class of the errors semgrasp raises on purpose (shown without a traceback)."""


class DataError(SemgraspError):
    """Bad input data: names the file, the field inside it, and the reason.

    `file` is the path of the offending file (or None when the data did not come from one),
    `field` a dotted path into it (``"shapes[3].points"``, ``"imageHeight"``) or None for the
    whole file, and `reason` a sentence a user can act on.
    """

    def __init__(self, file: str | PathLike[str] | None, field: str | None, reason: str) -> None:
        self.file = None if file is None else str(file)
        self.field = field
        self.reason = reason
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = self.file or "<input>"
        if self.field:
            where = f"{where}: {self.field}"
        return f"{where}: {self.reason}"

    def __reduce__(self):  # keeps the three parts when sent between worker processes
        return (type(self), (self.file, self.field, self.reason))
