"""CSV that a spreadsheet opens as data: the one writer of every CSV the toolkit makes.

Names in a CSV come from files a user may not have written (a class name in a dataset, a run
or model name in a record). A spreadsheet runs a cell that starts with ``=``, ``+``, ``-`` or
``@`` as a formula (and one starting with a tab or a carriage return may be taken as one):
``=HYPERLINK("http://…")`` in a class name would be a live link. `safe_cell` follows the
OWASP rule for CSV injection: such a text cell gets a leading ``'``, which spreadsheets show
as plain text. Numbers are never changed — not a number value (``-0.25``), nor text that
is a plain decimal number (``"-0.25"``, ``"1e-07"``, as a writer formats its numbers).
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def safe_cell(value: Any) -> Any:
    """`value` as a CSV cell: text starting with `FORMULA_STARTS` gets a leading ``'``
    unless it is a plain decimal number; anything else is returned as it is."""
    if isinstance(value, str) and value.startswith(FORMULA_STARTS) and not _NUMBER.fullmatch(value):
        return "'" + value
    return value


def csv_text(fieldnames: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    """CSV text (``\\n`` line ends) of the header `fieldnames` and `rows` (keys: fieldnames;
    one missing is an empty cell), every cell through `safe_cell`."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fieldnames, lineterminator="\n")
    writer.writerow({name: safe_cell(name) for name in fieldnames})
    writer.writerows({key: safe_cell(value) for key, value in row.items()} for row in rows)
    return buffer.getvalue()
