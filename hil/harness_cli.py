"""`hil demo` and `hil run SCENARIO`: the harness' subcommands (wired in by hil/cli.py)."""

from __future__ import annotations

import argparse
import functools
import shutil
import signal
import sys
import threading
from dataclasses import replace
from pathlib import Path

from hil import interrupts, staging
from hil.cli_types import non_negative_int, out_folder_problem
from hil.demo import DEFAULT_OUT, ROBOT_SIDE_MM, run, write_report
from hil.engine.bench import BenchError
from hil.fixtures import FixtureError
from hil.scenario import SCENARIOS_DIR, ScenarioError
from hil.targets import check_target
from hil.targets.base import CapabilityMissing, TargetError

DEMO_SCENARIO = "photo2_step"
RUN_OUT = Path("out/run")  # `hil run NAME` writes to out/run/NAME/ unless --out says otherwise
DEMO_FUZZ_CASES = 2000


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `demo` and `run` on the `hil` command's subparsers."""
    demo = subparsers.add_parser(
        "demo",
        help="closed-loop run on the simulator: ID assignment, Photo 2 step, report, plot",
        description=(
            "Two motor controllers on one bus of the simulator: ID assignment under chip "
            "select, the seed's Photo 2 step (50 -> 300 -> 50 mm/s) on the bench plant, a "
            "report of the figures against fixtures/limits, a PNG plot and an MCAP capture; "
            "a fault-injection campaign; then the whole robot (dsODO + two dsPID, plants, "
            "kinematics) drives one UMBmark square: its odometry error, distance, times and "
            "field map in the report, robot_path.png, robot.mcap and robot.rrd."
        ),
    )
    _common(demo, f"output folder (default {DEFAULT_OUT}/)")
    demo.add_argument(
        "--fuzz-cases",
        type=non_negative_int,
        default=DEMO_FUZZ_CASES,
        help=f"cases of the fault-injection campaign after the step (default {DEMO_FUZZ_CASES})",
    )
    demo.add_argument(
        "--robot-side",
        type=non_negative_int,
        default=ROBOT_SIDE_MM,
        metavar="MM",
        help=f"side of the whole robot's UMBmark square, 500..4900 mm (default {ROBOT_SIDE_MM}; "
        "0 skips the robot part)",
    )
    demo.set_defaults(func=_demo)
    runp = subparsers.add_parser(
        "run",
        help="run a scenario file (fixtures/scenarios/NAME.toml or a path)",
        description="Run a scenario's timeline on a target and check its measurements.",
    )
    known = ", ".join(sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml")))
    runp.add_argument("scenario", help=f"scenario name or path (known: {known})")
    runp.add_argument("--target", default="sim", help="sim (default), pty-sim or a serial URL")
    runp.add_argument("--bench", default=None,
                      help="sim: a bench file to run on (fixtures/benches/NAME.toml or a path)")
    _common(runp, f"output folder (default {RUN_OUT}/SCENARIO/, one per scenario)")
    runp.set_defaults(func=_run)


def _common(p: argparse.ArgumentParser, out_help: str) -> None:
    p.add_argument("--out", type=Path, default=None, help=out_help)
    p.add_argument("--json", action="store_true", help="also print and write the record as JSON")
    p.add_argument("--no-plot", action="store_true", help="do not write the PNG plots")
    p.add_argument("--no-capture", action="store_true",
                   help="do not write the captures (run.mcap, the demo's robot.mcap) nor .rrd")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def _demo(args: argparse.Namespace) -> int:
    args.scenario = DEMO_SCENARIO
    args.target = "sim"
    args.bench = None
    if args.out is None:
        args.out = DEFAULT_OUT
    return _run(args)


def _run(args: argparse.Namespace) -> int:
    if args.out is None:
        args.out = RUN_OUT / Path(args.scenario).stem
    try:
        check_target(args.target)
    except ValueError as e:
        print(f"hil run: --target: {e}", file=sys.stderr)
        return 2
    problem = out_folder_problem(args.out)
    if problem is not None:
        print(f"hil {getattr(args, 'command', 'run')}: {problem}", file=sys.stderr)
        return 2
    staged = staging.stage(args.out)  # an earlier run's folder stays whole until this one ends
    try:
        record = run(
            args.scenario,
            target_spec=args.target,
            out=staged,
            plot=not args.no_plot,
            capture=not args.no_capture,
            progress=not args.no_progress,
            fuzz_cases=getattr(args, "fuzz_cases", 0),
            bench=args.bench,
            robot_side_mm=getattr(args, "robot_side", 0),
        )
    except (ScenarioError, BenchError, FixtureError) as e:
        # FixtureError: any fixture file the run reads (a limits topic other than the
        # scenario's own) that does not pass its schema
        _unstage(staged, args.out)
        print(f"hil run: {e}", file=sys.stderr)
        return 2
    except (TargetError, CapabilityMissing) as e:
        _kept(staged, args.out)
        print(f"hil run: the target failed: {e}", file=sys.stderr)
        return 3
    except BaseException:
        _kept(staged, args.out)  # Ctrl-C, SIGTERM: the interrupted run's files are kept
        raise
    record = replace(record, artifacts={k: staging.moved(v, staged, args.out)
                                        for k, v in record.artifacts.items()})
    table = write_report(record, staged, args.json)
    staging.publish(staged, args.out)
    print(record.to_json() if args.json else table)
    return 0 if record.passed else 1


def _unstage(staged: Path, out: Path) -> None:
    """A run refused before it began: its staging folder goes (`out` is as it was)."""
    if staged != out:
        shutil.rmtree(staged, ignore_errors=True)


def _kept(staged: Path, out: Path) -> None:
    if staged != out:
        print(f"hil run: this run's files are in {staged}; {out} holds the earlier run, "
              "as it was", file=sys.stderr)


class _Terminated(KeyboardInterrupt):
    """SIGTERM during `hil run` / `hil demo`, raised as an interrupt: the same clean-up."""


def _closes_capture_on_sigterm(cmd):
    """SIGTERM (`timeout`, a CI runner, `kill`) stops `hil run` / `hil demo` as Ctrl-C does: the
    rig and the captures are closed in the run's `finally` (run.mcap readable as is, no `hil
    capture repair`), one line on stderr says so, exit status 143. A second SIGTERM during
    that clean-up is ignored (SIGKILL still ends it)."""

    @functools.wraps(cmd)
    def wrapped(args: argparse.Namespace) -> int:
        if threading.current_thread() is not threading.main_thread():
            return cmd(args)

        # Both interrupts wait for the end of a capture file's write (hil/interrupts.py), so
        # the file is whole when the run's `finally` closes it
        def on_term(signum, frame):
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            interrupts.interrupt(_Terminated())

        def on_int(signum, frame):
            interrupts.interrupt(KeyboardInterrupt())

        old = signal.signal(signal.SIGTERM, on_term)
        old_int = signal.signal(signal.SIGINT, on_int)
        try:
            return cmd(args)
        except _Terminated:
            what = getattr(args, "command", None) or "run"
            mcap = None if args.out is None else args.out / "run.mcap"
            cap = ("" if getattr(args, "no_capture", False) or mcap is None
                   or not mcap.exists() else f"; capture closed: {mcap}")
            print(f"hil {what}: terminated (SIGTERM): run stopped{cap}", file=sys.stderr)
            return 143
        finally:
            signal.signal(signal.SIGTERM, old)
            signal.signal(signal.SIGINT, old_int)

    return wrapped


_run = _closes_capture_on_sigterm(_run)  # `hil run` and `hil demo` (which calls _run)


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry (python -m hil.harness_cli demo) until hil/cli.py wires it in."""
    ap = argparse.ArgumentParser(prog="hil")
    add_parser(ap.add_subparsers(dest="command", required=True))
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
