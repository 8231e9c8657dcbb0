"""`semgrasp bench trials`: grasp trials per minute per method and worker count."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import add_backend_arguments, seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--methods",
        default="oracle,mask-grcnn",
        help="comma-separated sim methods (default oracle,mask-grcnn: the zoo's models); "
        "`semgrasp sim grasp --method list` lists them",
    )
    parser.add_argument("--trials", type=int, default=30, help="trials per run (default 30)")
    parser.add_argument(
        "--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)"
    )
    parser.add_argument("--size", default="160x120", help="camera image WxH (default 160x120)")
    parser.add_argument("--seed", type=seed_value, default=0)
    parser.add_argument(
        "--scenes",
        default=None,
        metavar="FILE",
        help="run the trials from the stored scenes of FILE (`semgrasp sim scenes`; its size "
        "and seed replace --size and --seed)",
    )
    for flag in ("--segmenter", "--grasp-net", "--detector"):
        parser.add_argument(flag, help=f"the methods' {flag[2:]} (default: the zoo's)")
    add_backend_arguments(parser)
    parser.add_argument(
        "--out",
        metavar="PATH",
        default="runs/bench/trials.json",
        help="where to write the record (default runs/bench/trials.json)",
    )


def run(args: argparse.Namespace) -> int:
    from rich.table import Table

    from semgrasp.commands.arguments import backend_of, parse_size
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.sim.trials_benchmark import run_trials_benchmark

    methods = tuple(m for m in args.methods.split(",") if m)
    if not methods:
        raise SemgraspError("--methods: name at least one method")
    if args.trials < 1 or any(count < 1 for count in args.workers):
        raise SemgraspError("--trials and --workers: at least 1")
    height, width = parse_size(args.size)
    options = {"segmenter": args.segmenter, "grasp_net": args.grasp_net, "detector": args.detector}
    result = run_trials_benchmark(
        methods=methods,
        trials=args.trials,
        workers=tuple(args.workers),
        size=(width, height),
        seed=args.seed,
        method_options={key: value for key, value in options.items() if value},
        backend=backend_of(args),
        scenes=args.scenes,
    )
    table = Table(title=f"sim grasp trials, {args.size}")
    columns = ("method", "workers", "trials", "wall s", "first trial s", "trials/min", "steady")
    for column in columns:
        table.add_column(column, justify="right")
    for run_ in result["runs"]:
        steady = run_["steady_trials_per_minute"]
        table.add_row(
            run_["method"],
            str(run_["workers"]),
            str(run_["trials"]),
            f"{run_['wall_s']:.1f}",
            f"{run_['first_trial_s']:.2f}",
            f"{run_['trials_per_minute']:.1f}",
            "-" if steady is None else f"{steady:.1f}",
        )
    console = SafeConsole()
    console.print(table)
    targets = result["targets"]
    for method, met in result["meets_targets"].items():
        verdict = "met" if met.get("trials_per_minute") else "not met"
        parts = [f"≥ {targets['trials_per_minute']:g} trials/min on 1 worker {verdict}"]
        if "speedup_1_to_2" in met:
            value = result["speedup"][method]
            verdict = "met" if met["speedup_1_to_2"] else "not met"
            parts.append(f"1 → 2 workers {value:.2f}× (≥ {targets['speedup_1_to_2']:g} {verdict})")
        console.print(f"{method}: " + "; ".join(parts), highlight=False)
    path = write_record(args.out, make_record("bench.trials", device=device_facts("cpu"), **result))
    console.print(f"record written to {path}")
    return 0
