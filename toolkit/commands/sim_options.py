"""Options shared by the `semgrasp sim` trial commands (no heavy imports)."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import add_backend_arguments, seed_value


def add_run_options(parser: argparse.ArgumentParser, *, trials: int, out: str) -> None:
    """Trials, seed, workers, shard, image size, catalogue, hand-eye calibration, output."""
    parser.add_argument("--trials", type=int, default=trials, help=f"trials (default {trials})")
    parser.add_argument(
        "--seed",
        type=seed_value,
        default=0,
        help="trial k draws from seed (S, k): same S, same trials",
    )
    parser.add_argument(
        "--workers", type=int, default=1, help="processes (spawned), each with its own renderer"
    )
    add_backend_arguments(parser)
    parser.add_argument(
        "--shard",
        default=None,
        metavar="i/n",
        help="run only trials k with k mod n = i (merge the records with `semgrasp sim merge`)",
    )
    parser.add_argument(
        "--size",
        default="160x120",
        help="camera image WxH (default 160x120: clutter-v1's, the zoo models' training size)",
    )
    parser.add_argument(
        "--shader",
        choices=("forward", "default"),
        default="forward",
        help="camera shaders: semgrasp's forward pack (default) or SAPIEN's default "
        "(clutter-v1's look; ~6 s more to a process's first picture on a software driver)",
    )
    parser.add_argument("--catalogue", default=None, help="an object catalogue YAML of yours")
    parser.add_argument(
        "--calibration-views",
        type=int,
        default=15,
        help="board views for the hand-eye calibration (default 15)",
    )
    parser.add_argument(
        "--calibration-noise",
        type=float,
        default=0.2,
        metavar="PX",
        help="corner detection noise in pixels (default 0.2)",
    )
    parser.add_argument(
        "--hand-eye-method",
        choices=("tsai", "park", "horaud", "andreff", "daniilidis"),
        default="tsai",
        help="the cv2.calibrateHandEye method whose estimate the robot uses (default tsai)",
    )
    parser.add_argument(
        "--out", default=out, metavar="PATH", help=f"the JSON record (default {out})"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def check_run_options(args: argparse.Namespace) -> tuple[tuple[int, int], tuple[int, int]]:
    """(shard (i, n), image size (width, height)) from the parsed options; errors for bad
    values."""
    from semgrasp.commands.arguments import parse_size
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.trial_runner import parse_shard

    if args.trials < 1:
        raise SemgraspError("--trials: at least 1")
    if args.workers < 1:
        raise SemgraspError("--workers: at least 1")
    if args.calibration_views < 3:
        raise SemgraspError("--calibration-views: at least 3")
    height, width = parse_size(args.size)
    return parse_shard(args.shard), (width, height)


def calibration_options(args: argparse.Namespace) -> dict:
    return {
        "calibration_views": args.calibration_views,
        "calibration_noise_px": args.calibration_noise,
        "calibration_method": args.hand_eye_method,
        "catalogue": args.catalogue,
    }


def add_perturb_option(parser: argparse.ArgumentParser, *, default: float, what: str) -> None:
    """``--perturb M``: nudge every settled pose by up to M metres and M radians."""
    parser.add_argument(
        "--perturb",
        type=float,
        default=default,
        metavar="M",
        help=f"nudge every settled pose by up to M metres and M radians {what}",
    )


def check_perturb(value: float) -> float:
    """`value` of ``--perturb``, or the error for one outside 0 … 1 mm."""
    from semgrasp.core.errors import SemgraspError

    if not 0 <= value <= 0.001:
        raise SemgraspError("--perturb: metres (and radians), from 0 to 0.001")
    return value


def refuse_given(args: argparse.Namespace, defaults: dict[str, object], why: str) -> None:
    """Refuse the options among `defaults` (dest → its default) given another value: they do
    not apply, for `why` (e.g. "with --scenes the scene file says these")."""
    from semgrasp.core.errors import SemgraspError

    given = [
        f"--{name.replace('_', '-')}" for name, v in defaults.items() if getattr(args, name) != v
    ]
    if given:
        raise SemgraspError(f"{', '.join(given)}: {why}; leave them out")
