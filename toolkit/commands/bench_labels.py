"""`semgrasp bench labels`: the share of a benchmark's validated grasp labels that execute
again when the scene is nudged (`semgrasp.sim.label_benchmark`)."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import seed_value
from semgrasp.commands.sim_options import add_perturb_option


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--benchmark", default="clutter-v2", help="a benchmark (default clutter-v2)"
    )
    parser.add_argument(
        "--split", default="test", help="its split whose scenes are made (default test)"
    )
    parser.add_argument(
        "--scenes", type=int, default=10, help="the split's first N scenes (default 10)"
    )
    parser.add_argument(
        "--sample", type=int, default=500, help="kept labels executed again (default 500)"
    )
    add_perturb_option(parser, default=1e-6, what="for the second execution (default 1e-6)")
    parser.add_argument(
        "--seed", type=seed_value, default=0, help="draws the sample and the nudges"
    )
    parser.add_argument(
        "--out",
        metavar="PATH",
        default="runs/bench/labels.json",
        help="where to write the record (default runs/bench/labels.json)",
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.console import SafeConsole
    from semgrasp.commands.sim_options import check_perturb
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import make_record, write_record
    from semgrasp.sim.label_benchmark import run_label_benchmark

    if args.scenes < 1 or args.sample < 1:
        raise SemgraspError("--scenes and --sample: at least 1")
    result = run_label_benchmark(
        benchmark=args.benchmark,
        split=args.split,
        scenes=args.scenes,
        sample=args.sample,
        perturbation=check_perturb(args.perturb),
        seed=args.seed,
    )
    if not result["sample"]:
        raise SemgraspError(
            f"{args.benchmark} {args.split}: no label was kept in {args.scenes} scenes"
        )
    met = result["meets_targets"]["still_succeed_share"]
    SafeConsole().print(
        f"{result['labels_kept']} of {result['labels_executed']} labels kept "
        f"({100 * result['kept_share']:.1f} %) in {result['scenes']} {args.split} scenes; "
        f"{result['still_succeed']} of {result['sample']} executed again succeed "
        f"({100 * result['still_succeed_share']:.1f} %, target ≥ 97 % "
        f"{'met' if met else 'not met'})",
        highlight=False,
    )
    path = write_record(args.out, make_record("bench.labels", **result))
    SafeConsole().print(f"record written to {path}", highlight=False)
    return 0
