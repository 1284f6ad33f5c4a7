"""`hil bringup run`: test N dsPID boards at once on a bring-up station (docs/bringup.md).

Everything the run needs is checked before any board is powered: the slots and their
targets, the faults (simulator only), the serial numbers (one per slot: --serial, or scanned,
one line per slot on stdin), the limits files and the output folder. A bad one is one line on
stderr naming it and how to fix it, and exit status 2. Then every slot runs its own OpenHTF
test; the exit status is 0 when every board passed, 1 when one did not.

`hil bringup report` (and `serve`) come from hil/bringup/report_cli.py when it is there.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path
from typing import TextIO

from hil import fixtures, schemas
from hil.bringup.faults import FAULTS, check_fault
from hil.bringup.plugs import SlotConfig, scan_serials
from hil.bringup.station import (
    DEFAULT_OUT,
    SERIAL_PATTERN,
    SerialError,
    Station,
    check_serials,
    quiet_openhtf,
)
from hil.cli_types import positive_int
from hil.targets import check_target

MAX_SLOTS = 64


class InputError(ValueError):
    """Bad input to `hil bringup run`: the message says what, where and how to fix it."""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `bringup` (with `run`, and `report` when hil.bringup.report_cli exists)."""
    p = subparsers.add_parser(
        "bringup", help="factory bring-up of dsPID boards: an OpenHTF test station",
        description="Factory bring-up of dsPID motor-controller boards on an OpenHTF test "
                    "station (docs/bringup.md).")
    sub = p.add_subparsers(dest="bringup_command", required=True, metavar="SUBCOMMAND")
    run = sub.add_parser(
        "run", help="test N boards at once, one OpenHTF test per slot",
        description="Run the bring-up procedure on every slot at once; one OpenHTF record "
                    "per board in --out. Exit 0: every board passed; 1: some did not; "
                    "2: bad input (nothing was run).")
    run.add_argument("--slots", type=positive_int, default=None,
                     help="number of slots (default: the serial numbers given, or the "
                          "station file's slots, or 1)")
    run.add_argument("--serial", action="append", default=[], metavar="SN",
                     help="a board's serial number, once per slot in slot order; without it "
                          "the serial numbers are read from stdin, one line per slot (a "
                          "barcode scanner types a line)")
    run.add_argument("--station-file", default=None, metavar="FILE",
                     help="a station file: its name, batch and [[slot]] targets "
                          "(fixtures/stations/NAME.toml or a path)")
    run.add_argument("--target", default="sim",
                     help="the target of every slot: sim (default) or a serial URL/device "
                          "(one board per port; use a station file for several ports)")
    run.add_argument("--fault", action="append", default=[], metavar="SLOT:NAME",
                     help="sim: make slot SLOT's board faulty; NAME is one of "
                          + ", ".join(FAULTS))
    run.add_argument("--batch", default=None, help="the production batch (record metadata)")
    run.add_argument("--station", default=None, help="the station's name (record metadata)")
    run.add_argument("--out", type=Path, default=None,
                     help=f"the records' folder (default {DEFAULT_OUT}/)")
    run.add_argument("--db-url", default=None,
                     help="the station database for hil.bringup.records (when installed)")
    run.add_argument("--limits", default="bringup",
                     help="the procedure's limits (fixtures/limits/NAME.toml or a path; "
                          "default bringup)")
    run.add_argument("--known-serials", type=Path, default=None, metavar="FILE",
                     help="a file of the batch's serial numbers, one a line: any other is "
                          "refused")
    run.add_argument("--serial-pattern", default=SERIAL_PATTERN,
                     help=f"what a serial number looks like (regex; default {SERIAL_PATTERN})")
    run.add_argument("--phase-timeout", type=float, default=60.0, metavar="S",
                     help="wall seconds a phase may take before its slot counts as hung "
                          "(default 60)")
    run.add_argument("--pace", action="store_true",
                     help="sim: keep the simulator to wall time, as real boards run")
    run.add_argument("--workers", choices=("threads", "processes"), default="threads",
                     help="run the slots as threads of this process (default) or each in a "
                          "forked process of its own (simulated slots are CPU-bound: "
                          "processes use every core)")
    run.set_defaults(func=_run)
    try:
        report_cli = importlib.import_module("hil.bringup.report_cli")
    except ModuleNotFoundError as e:
        if e.name != "hil.bringup.report_cli":
            raise
    else:
        report_cli.add_report_parser(sub)


def _out_problem(out: Path) -> str | None:
    if out.exists() and not out.is_dir():
        return f"--out {out}: is a file, not a folder; give a folder (created when missing)"
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        return f"--out {out}: {parent} is not a writable folder; give a folder you can write to"
    return None


def parse_faults(items: list[str], slots: int) -> dict[int, str]:
    """--fault SLOT:NAME items as {slot: name}; InputError names the bad one."""
    out: dict[int, str] = {}
    for item in items:
        slot_text, sep, name = item.partition(":")
        if not sep or not slot_text.strip().isdigit():
            raise InputError(f"--fault {item!r}: write SLOT:NAME, e.g. --fault 2:encoder_swapped")
        slot = int(slot_text)
        if slot >= slots:
            raise InputError(f"--fault {item!r}: slot {slot} is not one of 0..{slots - 1}")
        try:
            check_fault(name)
        except ValueError as e:
            raise InputError(f"--fault {item!r}: {e}") from None
        if slot in out:
            raise InputError(f"--fault {item!r}: slot {slot} has a fault already "
                             f"({out[slot]}); one per slot")
        out[slot] = name
    return out


def plan(args: argparse.Namespace, stdin: TextIO) -> Station:
    """The station the arguments describe, every input checked; InputError (or a
    FixtureError/SerialError, ValueErrors too) when one is bad."""
    from hil.bringup import procedure

    station_name, batch = args.station, args.batch
    slot_specs: list[schemas.StationSlot] | None = None
    if args.station_file is not None:
        _, _, sf = fixtures.load("stations", args.station_file, schemas.StationFile)
        slot_specs = list(sf.slot)
        station_name = station_name or sf.station
        batch = batch if batch is not None else sf.batch
    count = args.slots or (len(slot_specs) if slot_specs else len(args.serial) or 1)
    if count > MAX_SLOTS:
        raise InputError(f"--slots {count}: at most {MAX_SLOTS}")
    if slot_specs is not None and count != len(slot_specs):
        raise InputError(f"--slots {count}: the station file {args.station_file} has "
                         f"{len(slot_specs)} slot(s); drop --slots or make them agree")
    if slot_specs is None:
        slot_specs = [schemas.StationSlot(target=args.target) for _ in range(count)]
    faults = parse_faults(args.fault, count)
    for i, spec in enumerate(slot_specs):
        try:
            check_target(spec.target)
        except ValueError as e:
            raise InputError(f"slot {i}: {e}") from None
        if spec.fault is not None:
            try:
                check_fault(spec.fault)
            except ValueError as e:
                raise InputError(f"slot {i} (station file): {e}") from None
            faults.setdefault(i, spec.fault)
    for slot, name in faults.items():
        if slot_specs[slot].target != "sim":
            raise InputError(f"--fault {slot}:{name}: slot {slot} is {slot_specs[slot].target}, "
                             "a real board; faults are for simulated slots")
    limits = procedure.load_limits(args.limits)
    out = args.out or DEFAULT_OUT
    problem = _out_problem(out)
    if problem:
        raise InputError(problem)
    known = None
    if args.known_serials is not None:
        try:
            known = {ln.strip() for ln in args.known_serials.read_text().splitlines()
                     if ln.strip() and not ln.startswith("#")}
        except OSError as e:
            raise InputError(f"--known-serials {args.known_serials}: {e.strerror}") from None
    if args.serial:
        serials = list(args.serial)
    else:
        try:
            serials = scan_serials(stdin, count, sys.stderr if stdin.isatty() else None)
        except EOFError as e:
            raise InputError(str(e)) from None
    serials = check_serials(serials, count, pattern=args.serial_pattern, known=known)
    if args.phase_timeout <= 0:
        raise InputError(f"--phase-timeout {args.phase_timeout:g}: give seconds > 0")
    slots = [SlotConfig(i, spec.target, faults.get(i), baud=spec.baud, seed=1 + i,
                        pace=args.pace) for i, spec in enumerate(slot_specs)]
    return Station(slots, serials, station=station_name or "station", batch=batch or "",
                   out_dir=out, db_url=args.db_url, limits=limits,
                   phase_timeout_s=args.phase_timeout, console=sys.stdout,
                   workers=args.workers)


def _run(args: argparse.Namespace, stdin: TextIO | None = None) -> int:
    try:
        station = plan(args, stdin or sys.stdin)
    except (InputError, SerialError, fixtures.FixtureError, ValueError) as e:
        print(f"hil bringup run: {e}", file=sys.stderr)
        return 2
    quiet_openhtf()
    results = station.run()
    passed = sum(r.passed for r in results)
    print(f"{passed} of {len(results)} board(s) passed; records in {station.out_dir}/")
    return 0 if passed == len(results) else 1
