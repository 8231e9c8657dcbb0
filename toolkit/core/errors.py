"""Error types that say which file, which field and why."""

from __future__ import annotations

from os import PathLike


def printable(text: str) -> str:
    """`text` with what cannot be shown or written as UTF-8 replaced by U+FFFD.

    File names that are not valid UTF-8 arrive in Python as lone surrogates
    (``surrogateescape``); printed or written to a JSON record as they are, they raise
    `UnicodeEncodeError`.
    """
    try:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "replace")
    except UnicodeEncodeError:  # a surrogate no file name decodes to (below U+DC80)
        return text.encode("utf-8", "surrogatepass").decode("utf-8", "replace")


class SemgraspError(Exception):
    """Base class of the errors semgrasp raises on purpose (shown without a traceback)."""


class ClassOrderNote(UserWarning):
    """Two class lists hold the same names in another order; ids were remapped by name
    (`semgrasp.core.class_match`). The command line prints it as one ``note:`` line."""


class DataError(SemgraspError):
    """Bad input data: names the file, the field inside it, and the reason.

    `file` is the path of the offending file (or None when the data did not come from one),
    `field` a dotted path into it (``"shapes[3].points"``, ``"imageHeight"``) or None for the
    whole file, and `reason` a sentence a user can act on.
    """

    def __init__(self, file: str | PathLike[str] | None, field: str | None, reason: str) -> None:
        self.file = None if file is None else printable(str(file))
        self.field = None if field is None else printable(field)
        self.reason = printable(reason)
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = self.file or "<input>"
        if self.field:
            where = f"{where}: {self.field}"
        return f"{where}: {self.reason}"

    def __reduce__(self):  # keeps the three parts when sent between worker processes
        return (type(self), (self.file, self.field, self.reason))
