"""`semgrasp zoo list`: the shipped (or a given) zoo's models as a table or JSON."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--zoo", default=None, metavar="DIR", help="another zoo folder")
    parser.add_argument(
        "--json", action="store_true", help="a JSON list of objects (name, task, file, …)"
    )


def run(args: argparse.Namespace) -> int:
    import json

    from rich.table import Table

    from semgrasp.commands.console import SafeConsole
    from semgrasp.models.pretrained import zoo_dir, zoo_entries

    entries = zoo_entries(args.zoo)
    if args.json:
        rows = [{**e.to_json(), "path": str(e.path)} for e in entries]
        print(json.dumps(rows, indent=2))
        return 0
    if not entries:
        print(f"no models in {zoo_dir(args.zoo)} (no manifest.json there)")
        return 1
    table = Table(title=f"model zoo: {zoo_dir(args.zoo)}")
    for column in ("name", "task", "builder", "MB", "data", "measured"):
        table.add_column(column, no_wrap=column == "name")
    for e in entries:
        data = " v".join(str(v) for v in e.data.values())
        table.add_row(e.name, e.task, e.builder, f"{e.bytes / 1e6:.1f}", data, headline(e.records))
    SafeConsole().print(table)
    return 0


def headline(records: dict) -> str:
    """The main number of the record on a whole test split (``test miou 0.519``)."""
    for key, values in records.items():
        if key.endswith("/test") and isinstance(values, dict):
            for name, value in values.items():
                if isinstance(value, float):
                    return f"test {name} {value:.3f}"
    return ""
