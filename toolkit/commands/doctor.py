"""`semgrasp doctor`: report versions, device, OpenCV, the Vulkan driver and a render probe."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--no-render", action="store_true", help="skip the SAPIEN render probe")
    parser.add_argument(
        "--render-timeout",
        type=float,
        default=180.0,
        metavar="SECONDS",
        help="give up on the render probe after this long (default 180)",
    )
    parser.add_argument("--json", metavar="PATH", help="also write the report as a JSON record")


def run(args: argparse.Namespace) -> int:
    from rich.table import Table

    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.records import make_record, write_record
    from semgrasp.doctor import FAIL, checks_to_json, run_doctor

    console = SafeConsole()
    with console.status("checking the installation…"):
        checks = run_doctor(render=not args.no_render, render_timeout_s=args.render_timeout)
    table = Table(title="semgrasp doctor", show_lines=False)
    table.add_column("check")
    table.add_column("status")
    table.add_column("detail", overflow="fold")
    colours = {"ok": "green", "warn": "yellow", "fail": "red"}
    for check in checks:
        table.add_row(check.name, f"[{colours[check.status]}]{check.status}[/]", check.detail)
    console.print(table)
    failed = [check.name for check in checks if check.status == FAIL]
    if args.json:
        path = write_record(
            args.json, make_record("doctor", checks=checks_to_json(checks), failed=failed)
        )
        console.print(f"record written to {path}")
    if failed:
        console.print(
            f"[red]not ready:[/] {', '.join(failed)} failed; see the detail above "
            "(`make setup` installs everything semgrasp needs)"
        )
        return 1
    console.print("[green]ready[/]")
    return 0
