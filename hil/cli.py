"""The `hil` command: one entry point, each part of the rig registers its own subcommands."""

from __future__ import annotations

import argparse
import importlib
import os
import sys

# Modules with an `add_parser(subparsers)` function; each subcommand sets `func`
# (parsed args -> exit status). Imported in this order, so `hil --help` lists them so.
COMMAND_MODULES = (
    "hil.harness_cli",  # demo, run
    "hil.sim.cli",  # sim
    "hil.fuzz.cli",  # fuzz
    "hil.fuzz.arrival_cli",  # arrival
    "hil.capture.cli",  # capture, tap, decode, stats, view, export
    "hil.robot.cli",  # umbmark
    "hil.farm.cli",  # farm
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every part's subcommands."""
    ap = argparse.ArgumentParser(
        prog="hil",
        description="dsNavCon HIL rig: simulator, harness, fuzzing and capture tools.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `hil` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("hil: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (`hil sim ... | head`): stop quietly, as a Unix filter does.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


if __name__ == "__main__":
    sys.exit(main())
