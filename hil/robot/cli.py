"""`hil umbmark`: odometry calibration of the simulated robot (docs/umbmark.md)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

DEFAULT_OUT = Path("out/umbmark")


def add_parser(sub) -> None:
    """Register `umbmark`."""
    p = sub.add_parser(
        "umbmark",
        help="UMBmark on the whole simulated robot: measure, correct dsODO, measure again",
        description="Run the 4 m x 4 m UMBmark square clockwise and counter-clockwise on the "
        "whole robot (dsODO + two dsPID, plants, kinematics), compute the wheel-diameter and "
        "wheelbase corrections (Borenstein & Feng), load them into dsODO with `M` over "
        "telemetry and run again. Writes report.png, report.txt and runs.json.",
    )
    p.add_argument("--robot", default="rino_umbmark",
                   help="robot file in fixtures/robots (or a path) with its systematic and "
                   "random errors (default: rino_umbmark)")
    p.add_argument("--side", type=int, default=4000, metavar="MM",
                   help="side of the square in mm (default 4000)")
    p.add_argument("--runs", type=int, default=5, help="runs per direction (default 5)")
    p.add_argument("--seed", type=int, default=1, help="noise seed of the campaign (default 1)")
    p.add_argument("--workers", type=int, default=0,
                   help="engines run side by side (default: one per CPU)")
    p.add_argument("--wheelbase", type=float, metavar="MM",
                   help="override the robot's actual wheelbase (mm)")
    p.add_argument("--left", type=float, metavar="MM",
                   help="override the actual left wheel diameter (mm)")
    p.add_argument("--right", type=float, metavar="MM",
                   help="override the actual right wheel diameter (mm)")
    p.add_argument("--timing", choices=("timed", "zero"),
                   help="the MCUs' time model (default: the bench's, timed): zero runs the "
                   "firmware in zero time, about twice as fast, and blind to interrupt races "
                   "(docs/vmcu.md \"Time\"); UMBmark measures geometry, which it does not change")
    p.add_argument("-o", "--out", type=Path, default=DEFAULT_OUT,
                   help=f"output folder (default {DEFAULT_OUT})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the campaign and write the report; exit 2 on bad input."""
    from hil.engine.bench import BenchError
    from hil.robot.umbmark import render_report, report_table
    from hil.robot.umbmark_run import Campaign, umbmark

    overrides = tuple((k, v) for k, v in (("wheelbase_mm", args.wheelbase),
                                          ("wheel_diameter_left_mm", args.left),
                                          ("wheel_diameter_right_mm", args.right))
                      if v is not None)
    campaign = Campaign(robot=args.robot, side_mm=args.side, runs=args.runs, seed=args.seed,
                        workers=args.workers, overrides=overrides, timing=args.timing or "")
    try:
        campaign.check()
    except (ValueError, BenchError) as e:
        print(f"hil umbmark: {e}", file=sys.stderr)
        return 2
    if args.out.exists() and not args.out.is_dir():
        print(f"hil umbmark: --out {args.out} is a file; give a folder", file=sys.stderr)
        return 2
    total = 4 * campaign.runs
    done = 0
    t0 = time.monotonic()

    def progress(r) -> None:
        nonlocal done
        done += 1
        print(f"  [{done:2}/{total}] {r.direction:3} run {r.index + 1}: error "
              f"({r.err_x_mm:+8.1f}, {r.err_y_mm:+8.1f}) mm", file=sys.stderr)

    print(f"hil umbmark: {campaign.robot}, {campaign.side_mm} mm square, {campaign.runs} runs "
          "each way, before and after the correction", file=sys.stderr)
    outcome = umbmark(campaign, progress)
    wall = time.monotonic() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    table = report_table(outcome.before, outcome.after)
    png = render_report(outcome.before, outcome.after, outcome.runs_before, outcome.runs_after,
                        args.out / "report.png", title=f"UMBmark, robot {campaign.robot}")
    (args.out / "report.txt").write_text(table + f"\nwall time {wall:.1f} s\n")
    (args.out / "runs.json").write_text(json.dumps({
        "robot": campaign.robot, "side_mm": campaign.side_mm, "seed": campaign.seed,
        "loaded": outcome.before.corrected.supervisor_constants(),
        "reduction": outcome.reduction,
        "runs": [{"phase": phase, "direction": r.direction, "index": r.index,
                  "err_x_mm": r.err_x_mm, "err_y_mm": r.err_y_mm}
                 for phase, runs in (("before", outcome.runs_before),
                                     ("after", outcome.runs_after)) for r in runs],
    }, indent=2) + "\n")
    print(table)
    print(f"E_max,syst {outcome.before.e_max_syst:.1f} mm -> {outcome.after.e_max_syst:.1f} mm: "
          f"{outcome.reduction:.1f}x smaller; {wall:.1f} s wall; report {png}")
    return 0
