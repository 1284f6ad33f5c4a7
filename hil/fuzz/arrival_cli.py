"""`hil arrival`: interrupt-arrival fuzzing of dsPID's critical sections (hil/fuzz/arrival.py).

    hil arrival --seed 1 --trials 2000 [--stretch 2000] [--firmware PATH.so] [--json]
    hil arrival --replay fixtures/fuzz/arrival/int0_unmasked_take.json

Exit status: 0 nothing lost, 1 counts lost (a finding, minimised and saved as a reproducer in
OUT/arrival/), 2 usage errors.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

from hil.cli_types import non_negative_int, positive_int
from hil.engine.process import SimError, built_firmwares, node_object
from hil.fuzz import arrival
from hil.fuzz.reproducer import OUT


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register `arrival` on the `hil` command's subparsers."""
    p = subparsers.add_parser("arrival", help="interrupt-arrival fuzzing (timed vmcu)",
                              description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=non_negative_int, default=1, help="seed (default 1)")
    p.add_argument("--trials", type=positive_int, default=2000,
                   help="polls swept against the heartbeat (default 2000)")
    p.add_argument("--stretch", type=non_negative_int, default=2000,
                   help="cycles of the seeded pauses that widen windows (default 2000)")
    p.add_argument("--firmware", default="dspid",
                   help="a firmware name or a node object (.so) path (default dspid)")
    p.add_argument("--replay", type=Path, help="run a reproducer's case and print its verdict")
    p.add_argument("--out", type=Path, default=OUT,
                   help=f"reproducers go to OUT/arrival (default {OUT})")
    p.add_argument("--no-minimise", action="store_true", help="save a finding as found")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=main)
    return p


def _firmware_problem(firmware: str) -> str | None:
    """Why --firmware names nothing that can run, or None."""
    if firmware.endswith(".so") or "/" in firmware:
        return None if Path(firmware).is_file() else "no such node object (.so) file"
    if node_object(firmware).exists():
        return None
    known = ", ".join(built_firmwares()) or "none"
    return (f"no firmware of that name is built ({node_object(firmware)}); built: {known} "
            "(make -C firmware, or set HIL_BUILD)")


def _report(result: arrival.ArrivalResult, as_json: bool, saved: Path | None) -> None:
    doc = {"case": asdict(result.case), "reported": result.reported, "truth": result.truth,
           "lost": result.lost, "replies": result.replies, "window_ns": result.window_ns,
           "passed": result.passed, "reproducer": str(saved) if saved else None}
    if as_json:
        print(json.dumps(doc, indent=1))
        return
    verdict = "PASS" if result.passed else "FAIL"
    print(f"{verdict}: {result.case.trials} polls swept across {result.window_ns} ns; the "
          f"polls reported {result.reported} counts of {result.truth} "
          f"({result.lost} lost, {result.replies} replies)")
    if saved:
        print(f"reproducer: {saved}")


def main(args: argparse.Namespace) -> int:
    problem = _firmware_problem(args.firmware)
    if problem is not None:
        print(f"hil arrival: --firmware {args.firmware}: {problem}", file=sys.stderr)
        return 2
    try:
        if args.replay is not None:
            case = arrival.load(args.replay)
            if args.firmware != "dspid":
                case = arrival.ArrivalCase(**{**asdict(case), "firmware": args.firmware})
            result = arrival.run_counts(case)
            _report(result, args.json, None)
            return 0 if result.passed else 1
        case = arrival.ArrivalCase(seed=args.seed, trials=args.trials, stretch=args.stretch,
                                   firmware=args.firmware)
        result = arrival.run_counts(case)
        saved = None
        if not result.passed:
            small = case if args.no_minimise else arrival.minimise(case)
            result = arrival.run_counts(small)
            name = f"counts-seed{small.seed}-stretch{small.stretch}-n{small.trials}.json"
            saved = arrival.save(result, args.out / "arrival" / name,
                                 note=f"found by hil arrival on {case.firmware}")
        _report(result, args.json, saved)
        return 0 if result.passed else 1
    except (ValueError, SimError) as e:  # SimError: no such firmware built
        print(f"hil arrival: {e}", file=sys.stderr)
        return 2
