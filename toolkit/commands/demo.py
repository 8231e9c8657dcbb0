"""semgrasp demo: the end-to-end run on data the toolkit makes itself, ending in a report."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.demo import PROFILES

    parser.add_argument("--out", default="runs/demo", help="output folder (default runs/demo)")
    parser.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="default",
        help="sizes: default (the demo, minutes on a laptop CPU) or tiny (seconds, for tests)",
    )
    parser.add_argument(
        "--seed", type=seed_value, default=0, help="seed of the data and the trials"
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace an earlier demo's --out folder"
    )
    parser.add_argument("--dry-run", action="store_true", help="print the stages, run nothing")


def run(args: argparse.Namespace) -> int:
    from semgrasp.demo import PROFILES, demo_steps, run_demo

    out = Path(args.out)
    profile = PROFILES[args.profile]
    if args.dry_run:
        for step in demo_steps(out, profile, args.seed):
            print(f"# {step.title}\nsemgrasp {shlex.join(step.argv)}")
        return 0
    seconds = run_demo(out, profile, args.seed, overwrite=args.overwrite)
    print(f"demo done in {sum(seconds.values()) / 60:.1f} min; per stage:")
    for title, value in seconds.items():
        print(f"  {value:7.1f} s  {title}")
    print(f"report: {out / 'report' / 'report.md'}")
    return 0
