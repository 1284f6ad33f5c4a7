"""The `hil` command: one entry point, each part of the rig registers its own subcommands."""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import os
import sys
from collections.abc import Sequence
from typing import Any

DISTRIBUTION = "dsnavcon-hil"  # the package's name in pyproject.toml: its metadata

# Modules with an `add_parser(subparsers)` function; each subcommand sets `func`
# (parsed args -> exit status). Imported in this order, so `hil --help` lists them so.
COMMAND_MODULES = (
    "hil.harness_cli",  # demo, run
    "hil.sim.cli",  # sim
    "hil.fuzz.cli",  # fuzz
    "hil.fuzz.arrival_cli",  # arrival
    "hil.capture.cli",  # capture, tap, decode, stats, view, export
    "hil.robot.cli",  # umbmark
    "hil.bringup.cli",  # bringup run (and report, serve: hil/bringup/report_cli.py)
    "hil.farm.cli",  # farm
    "hil.mutate.cli",  # mutate
)


def version() -> str:
    """The installed package's version, from its metadata (pyproject.toml's, one source)."""
    return importlib.metadata.version(DISTRIBUTION)


class _Version(argparse.Action):
    """--version: print `hil VERSION` and exit; without package metadata say how to get it."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: Any = argparse.SUPPRESS, help: str | None = None) -> None:
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        try:
            text = version()
        except importlib.metadata.PackageNotFoundError:
            parser.exit(1, f"{parser.prog}: no package metadata of {DISTRIBUTION}: this hil "
                           "is not installed; install it (`pip install -e .` in the checkout, "
                           "as scripts/bootstrap.sh does, or a wheel)\n")
        print(f"{parser.prog} {text}")
        parser.exit(0)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every part's subcommands."""
    ap = argparse.ArgumentParser(
        prog="hil",
        description="dsNavCon HIL rig: simulator, harness, fuzzing and capture tools.",
    )
    ap.add_argument("--version", action=_Version,
                    help=f"print the version of the installed {DISTRIBUTION} and exit")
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
