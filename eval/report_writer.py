"""Write a `Leaderboard` as Markdown (GitHub), self-contained HTML, CSV per table and JSON.

Layout of the output folder::

    report.md            tables, then figures linked from plots/
    report.html          the same tables with the figures embedded (base64 PNG), no assets
    report.json          the rows as numbers (fractions), references, skipped records
    results.csv          every result, one per line (`semgrasp.eval.record_frame.frame_csv`)
    <table>.csv          our rows of each non-empty table (fractions, as in the records)
    <table>_reference.csv  the papers' rows of that table
    plots/NN_<name>.png

Our rows and the papers' rows are separate tables everywhere. CSV cells are raw values: a
``pct`` column holds the fraction, ``pct_pm`` adds ``<key>_std`` and ``<key>_folds``, ``ci``
is split into ``<key>_low`` and ``<key>_high``; text that a spreadsheet would run as a formula
is quoted (`semgrasp.core.csv_safe`). Text from the records is escaped in both documents: HTML in
report.html, HTML and Markdown (``\\ [ ] |``, line breaks) in report.md.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from semgrasp.core.atomic import atomic_write_bytes, atomic_write_json, atomic_write_text
from semgrasp.core.csv_safe import csv_text
from semgrasp.core.terminal import shown
from semgrasp.eval.leaderboard import REFERENCE_COLUMNS, Column, Leaderboard, Table, is_missing
from semgrasp.eval.record_frame import csv_value
from semgrasp.eval.report_plots import Plot

DASH = "—"


def format_cell(column: Column, row: dict[str, Any]) -> str:
    """The text shown for `row`'s value of `column` (DASH when there is none)."""
    value = row.get(column.key)
    if is_missing(value):
        return DASH
    kind = column.kind
    if kind == "pct":
        return f"{100.0 * value:.2f}"
    if kind == "pct_pm":
        std, folds = row.get(f"{column.key}_std"), row.get(f"{column.key}_folds")
        text = f"{100.0 * value:.2f}"
        if not is_missing(std) and folds and folds > 1:
            text += f" ± {100.0 * std:.2f}"
        if folds:
            text += f" ({int(folds)})"
        return text
    if kind == "ci":
        return f"{100.0 * value[0]:.1f}–{100.0 * value[1]:.1f}"
    if kind == "int":
        return str(int(value))
    if kind.startswith("num"):
        return f"{float(value):.{int(kind[3:])}f}"
    return str(value)


def _csv_cells(column: Column, row: dict[str, Any]) -> dict[str, Any]:
    value = row.get(column.key)
    if column.kind == "ci":
        pair = value if isinstance(value, (list, tuple)) else (None, None)
        return {f"{column.key}_low": csv_value(pair[0]), f"{column.key}_high": csv_value(pair[1])}
    cells = {column.key: csv_value(value)}
    if column.kind == "pct_pm":
        for suffix in ("_std", "_folds"):
            cells[column.key + suffix] = csv_value(row.get(column.key + suffix))
    return cells


def table_csv(columns: list[Column], rows: list[dict[str, Any]]) -> str:
    """CSV text of `rows` (header: the column keys, expanded as the module docstring says)."""
    lines = [{k: v for c in columns for k, v in _csv_cells(c, row).items()} for row in rows]
    header = list({k: None for c in columns for k in _csv_cells(c, {})})
    return csv_text(header, lines)


def reference_columns(table: Table) -> list[Column]:
    """The table's columns that some reference row fills, then source, hardware, note."""
    used = [
        c
        for c in table.columns
        if c.key != "record" and any(not is_missing(r.get(c.key)) for r in table.references)
    ]
    extra = [c for c in REFERENCE_COLUMNS if any(r.get(c.key) for r in table.references)]
    return used + extra


_MD_ESCAPES = str.maketrans(
    {"\\": "\\\\", "[": "\\[", "]": "\\]", "|": "\\|", "\r": " ", "\n": " "}
)


def _md_escape(text: str) -> str:
    """`text` as inert Markdown on one line: no HTML (``<`` ``>`` ``&`` as entities), no link
    or image (``[`` ``]`` escaped), no table cell break (``|`` escaped, line breaks as spaces),
    no control character a terminal showing the file would obey (`shown`)."""
    return shown(html.escape(text, quote=False).translate(_MD_ESCAPES))


def _md_table(columns: list[Column], rows: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| " + " | ".join(_md_escape(c.header) for c in columns) + " |",
        "|" + "|".join("---" if c.kind == "text" else "---:" for c in columns) + "|",
    ]
    for row in rows:
        lines.append("| " + " | ".join(_md_escape(format_cell(c, row)) for c in columns) + " |")
    return lines


def render_markdown(board: Leaderboard, plots: list[Plot], title: str) -> str:
    lines = [f"# {_md_escape(title)}", ""]
    lines.append(
        f"{len(board.used)} records read. Percentages are of the records' fractions; "
        "reference rows are the numbers the papers report, on their hardware and data, in "
        "tables of their own."
    )
    for table in board.tables:
        if not table.rows and not table.references:
            continue
        lines += ["", f"## {table.title}", "", f"_{table.basis}_", ""]
        if table.rows:
            lines += _md_table(table.columns, table.rows)
        else:
            lines.append("No records of ours for this table.")
        if table.references:
            lines += ["", "Reported by the papers (not measured here):", ""]
            lines += _md_table(reference_columns(table), table.references)
        for note in table.notes:
            lines += ["", f"> {note}"]
    if plots:
        lines += ["", "## Figures", ""]
        for plot in plots:
            lines += [f"![{_md_escape(plot.title)}](plots/{plot.name}.png)", ""]
    if board.skipped:
        lines += ["", "## Skipped", ""]
        lines += [f"- {_md_escape(label)}: {_md_escape(reason)}" for label, reason in board.skipped]
    return "\n".join(lines).rstrip() + "\n"


def _html_table(columns: list[Column], rows: list[dict[str, Any]], css: str) -> list[str]:
    out = [f'<table class="{css}">', "<thead><tr>"]
    out += [f"<th>{html.escape(c.header)}</th>" for c in columns]
    out.append("</tr></thead><tbody>")
    for row in rows:
        cells = "".join(
            f'<td class="{"t" if c.kind == "text" else "n"}">'
            f"{html.escape(format_cell(c, row))}</td>"
            for c in columns
        )
        out.append(f"<tr>{cells}</tr>")
    out.append("</tbody></table>")
    return out


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; }
th { background: #f0f0f0; } td.n { text-align: right; font-variant-numeric: tabular-nums; }
table.reference { background: #fafaf0; } p.basis { color: #555; font-style: italic; }
figure { display: inline-block; margin: 0.5em; } img { max-width: 100%; }
"""


def _html_inline(text: str) -> str:
    """`text` escaped, its Markdown code spans (```x```) as ``<code>x</code>``."""
    parts = html.escape(text).split("`")
    if len(parts) % 2 == 0:  # an unpaired backtick: shown as it is
        return html.escape(text)
    return "".join(f"<code>{p}</code>" if k % 2 else p for k, p in enumerate(parts))


def render_html(board: Leaderboard, plots: list[Plot], title: str) -> str:
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        f"<p>{len(board.used)} records read. Reference rows are the numbers the papers report, "
        "on their hardware and data, in tables of their own.</p>",
    ]
    for table in board.tables:
        if not table.rows and not table.references:
            continue
        out += [
            f'<section id="{table.key}"><h2>{html.escape(table.title)}</h2>',
            f'<p class="basis">{html.escape(table.basis)}</p>',
        ]
        if table.rows:
            out += _html_table(table.columns, table.rows, "ours")
        else:
            out.append("<p>No records of ours for this table.</p>")
        if table.references:
            out.append("<p>Reported by the papers (not measured here):</p>")
            out += _html_table(reference_columns(table), table.references, "reference")
        out += [f"<blockquote>{_html_inline(note)}</blockquote>" for note in table.notes]
        out.append("</section>")
    if plots:
        out.append('<section id="figures"><h2>Figures</h2>')
        for plot in plots:
            data = base64.b64encode(plot.png).decode("ascii")
            out.append(
                f'<figure><img alt="{html.escape(plot.title)}" '
                f'src="data:image/png;base64,{data}"><figcaption>{html.escape(plot.title)}'
                "</figcaption></figure>"
            )
        out.append("</section>")
    if board.skipped:
        out.append('<section id="skipped"><h2>Skipped</h2><ul>')
        out += [
            f"<li><code>{html.escape(label)}</code>: {html.escape(reason)}</li>"
            for label, reason in board.skipped
        ]
        out.append("</ul></section>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def report_json(board: Leaderboard, plots: list[Plot]) -> dict[str, Any]:
    return {
        "tables": [
            {
                "key": t.key,
                "title": t.title,
                "basis": t.basis,
                "rows": t.rows,
                "references": t.references,
                "notes": t.notes,
            }
            for t in board.tables
        ],
        "records": [item.label for item in board.used],
        "skipped": [{"record": label, "reason": reason} for label, reason in board.skipped],
        "plots": [f"plots/{p.name}.png" for p in plots],
    }


def _refuse_to_replace(folder: Path, owned: set[str], board: Leaderboard, figures) -> None:
    """Refuse, before anything is written, a report whose files would replace one of yours
    (there, and not listed by an earlier report's ledger)."""
    from semgrasp.core.errors import SemgraspError

    names = [f"plots/{plot.name}.png" for plot in figures]
    for table in board.tables:
        names += [f"{table.key}.csv"] * bool(table.rows)
        names += [f"{table.key}_reference.csv"] * bool(table.references)
    names += ["report.md", "report.html", "results.csv", "report.json"]
    yours = [name for name in names if (folder / name).exists() and name not in owned]
    if yours:
        raise SemgraspError(
            f"--out {folder}: the report would replace {', '.join(yours[:4])}"
            f"{' …' if len(yours) > 4 else ''}, which semgrasp did not write; nothing was "
            "written: choose another --out or move them away"
        )


def write_report(
    board: Leaderboard, out: str | Path, title: str = "semgrasp leaderboard", plots: bool = True
) -> dict[str, Path]:
    """Write every output under `out` (module docstring); returns {what: path}."""
    from semgrasp.core.ownership import output_folder, owned_files
    from semgrasp.eval.report_plots import report_plots

    folder = Path(out)
    figures = report_plots(board) if plots else []
    # The folder may hold files of yours: nothing is refused, and only figures an earlier
    # report wrote (its ledger lists them) are replaced.
    with output_folder(folder, among_others=True, what="the report folder"):
        written: dict[str, Path] = {}
        owned = owned_files(folder)
        _refuse_to_replace(folder, owned, board, figures)
        for stale in sorted((folder / "plots").glob("[0-9][0-9]_*.png")):
            if f"plots/{stale.name}" in owned:  # a figure of an earlier report, not a file of yours
                stale.unlink()
        for plot in figures:
            path = folder / "plots" / f"{plot.name}.png"
            atomic_write_bytes(path, plot.png)
        for table in board.tables:
            if table.rows:
                path = folder / f"{table.key}.csv"
                atomic_write_text(path, table_csv(table.columns, table.rows))
                written[f"{table.key}.csv"] = path
            if table.references:
                path = folder / f"{table.key}_reference.csv"
                atomic_write_text(path, table_csv(reference_columns(table), table.references))
                written[f"{table.key}_reference.csv"] = path
        for name, text in (
            ("report.md", render_markdown(board, figures, title)),
            ("report.html", render_html(board, figures, title)),
        ):
            atomic_write_text(folder / name, text)
            written[name] = folder / name
        if board.frame is not None:
            from semgrasp.eval.record_frame import frame_csv

            atomic_write_text(folder / "results.csv", frame_csv(board.frame))
            written["results.csv"] = folder / "results.csv"
        atomic_write_json(folder / "report.json", report_json(board, figures))
        written["report.json"] = folder / "report.json"
        return written
