"""`semgrasp zoo verify`: every zoo file's size and sha256, and that its model loads."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--zoo", default=None, metavar="DIR", help="another zoo folder")


def run(args: argparse.Namespace) -> int:
    from semgrasp.models.pretrained import verify_zoo, zoo_dir

    results = verify_zoo(args.zoo)
    if not results:
        print(f"no models in {zoo_dir(args.zoo)} (no manifest.json there)")
        return 1
    failed = 0
    for entry, problem in results:
        if problem is None:
            print(f"ok      {entry.name}  {entry.sha256[:16]}…  {entry.bytes} bytes")
        else:
            failed += 1
            print(f"FAILED  {entry.name}: {problem}")
    print(f"{len(results) - failed} of {len(results)} models verified")
    return 1 if failed else 0
