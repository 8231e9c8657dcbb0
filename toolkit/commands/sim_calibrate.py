"""`semgrasp sim calibrate`: hand-eye calibration of the eye-in-hand camera, every method."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--views", type=int, default=15, help="board views (default 15)")
    parser.add_argument(
        "--noise", type=float, default=0.2, metavar="PX", help="corner noise, pixels (default 0.2)"
    )
    parser.add_argument("--size", default="320x240", help="camera image WxH (default 320x240)")
    parser.add_argument("--seed", type=seed_value, default=0)
    parser.add_argument(
        "--out", default="runs/sim/hand_eye.json", metavar="PATH", help="the JSON record"
    )


def run(args: argparse.Namespace) -> int:
    import math

    from rich.table import Table

    from semgrasp.commands.arguments import parse_size
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import make_record, write_record
    from semgrasp.sim.camera_geometry import intrinsics
    from semgrasp.sim.hand_eye import BoardSpec, calibrate
    from semgrasp.sim.robot import DEFAULT_MOUNT

    if args.views < 3 or args.noise < 0:
        raise SemgraspError("--views: at least 3; --noise: not negative")
    height, width = parse_size(args.size)
    fovy = math.radians(50.0)
    K = intrinsics(width, height, fovy)
    results = calibrate(
        DEFAULT_MOUNT, K, (width, height), views=args.views, noise_px=args.noise, seed=args.seed
    )
    table = Table(title=f"hand-eye: {args.views} views, {args.noise} px noise")
    for column in ("method", "rotation error °", "translation error mm"):
        table.add_column(column, justify="right")
    for result in results.values():
        table.add_row(
            result.method, f"{result.rotation_error_deg:.3f}", f"{result.translation_error_mm:.2f}"
        )
    console = SafeConsole()
    console.print(table)
    record = make_record(
        "sim.hand_eye",
        seed=args.seed,
        size=[width, height],
        fovy_deg=50.0,
        board={"corners": list(BoardSpec().corners), "square_m": BoardSpec().square},
        board_method="projected inner corners + Gaussian pixel noise, board pose by solvePnP",
        true_mount=DEFAULT_MOUNT.tolist(),
        methods={name: r.to_json() for name, r in results.items()},
    )
    console.print(f"record written to {write_record(args.out, record)}")
    return 0
