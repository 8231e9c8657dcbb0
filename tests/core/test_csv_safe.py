"""`csv_safe`: text a spreadsheet would run as a formula is quoted; numbers never change."""

from __future__ import annotations

import csv
import io

import pytest

from semgrasp.core.csv_safe import csv_text, safe_cell


@pytest.mark.parametrize(
    "text",
    ["=1+1", '=HYPERLINK("http://t.example")', "+1+1", "-2+3+cmd|' /C calc'!A0", "@SUM(A1)"]
    + ["\tx", "\rx", "-", "+", "-inf", "-1,5", "--1"],
)
def test_text_that_starts_a_formula_gets_a_quote(text):
    assert safe_cell(text) == "'" + text


@pytest.mark.parametrize(
    "value",
    [-0.25, -3, 0, 1e-07, "-0.25", "-3", "+1", "-.5", "1e-07", "-1E+05", "a=b", "cup", "", None],
)
def test_numbers_and_other_text_stay_as_they_are(value):
    assert safe_cell(value) is value


def test_csv_text_quotes_every_text_cell_it_writes():
    text = csv_text(["class", "share"], [{"class": "=cmd", "share": -0.5}, {"class": "cup"}])
    assert list(csv.reader(io.StringIO(text))) == [
        ["class", "share"],
        ["'=cmd", "-0.5"],
        ["cup", ""],
    ]
