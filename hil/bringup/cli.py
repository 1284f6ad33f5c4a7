"""`hil bringup run`: test N dsPID boards at once on a bring-up station (docs/bringup.md).

Everything the run needs is checked before any board is powered: the slots and their
targets, the faults (simulator only), the serial numbers (one per slot: --serial, or scanned,
one line per slot on stdin), the limits files and the output folder. A bad one is one line on
stderr naming it and how to fix it, and exit status 2. Then every slot runs its own OpenHTF
test; the exit status is 0 when every board passed, 1 when one did not (the station database
being out of reach does not change it: the runs are spooled for `hil bringup db sync`).
`--page PORT` serves the operator's page (hil/bringup/web.py) while the slots run.

`hil bringup report` and `hil bringup db sync` are hil/bringup/report_cli.py's.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from hil import fixtures, schemas
from hil.bringup import report_cli
from hil.bringup.defaults import DEFAULT_OUT, SERIAL_PATTERN, SQLITE_NAME
from hil.bringup.faults import FAULTS, check_fault
from hil.cli_types import (
    non_empty,
    out_folder_problem,
    positive_int,
    regex,
    tcp_port,
)
from hil.targets import check_target

if TYPE_CHECKING:
    from hil.bringup.station import Station
    from hil.bringup.web import PageServer

# OpenHTF (which installs its own Ctrl-C handler when imported) and SQLAlchemy are imported
# by `hil bringup run` itself, not when `hil` builds its parser (hil/bringup/defaults.py).

MAX_SLOTS = 64


class InputError(ValueError):
    """Bad input to `hil bringup run`: the message says what, where and how to fix it."""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register `bringup` with `run`, `report` and `db sync`."""
    p = subparsers.add_parser(
        "bringup", help="factory bring-up of dsPID boards: an OpenHTF test station",
        description="Factory bring-up of dsPID motor-controller boards on an OpenHTF test "
                    "station (docs/bringup.md).")
    sub = p.add_subparsers(dest="bringup_command", required=True, metavar="SUBCOMMAND")
    run = sub.add_parser(
        "run", help="test N boards at once, one OpenHTF test per slot",
        description="Run the bring-up procedure on every slot at once; per board an OpenHTF "
                    "JSON record and an HTML report in --out/<batch>/, the run in the station "
                    "database, the batch summary at the end. Exit 0: every board passed; 1: "
                    "some did not; 2: bad input (nothing was run).")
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
    run.add_argument("--farm", nargs="?", const="*", default=None, metavar="PATTERN",
                     help="one slot per free rig of the farm whose name matches PATTERN "
                          "(default *), each locked by its slot for the run (docs/farm.md "
                          "\"Bring-up over the farm\"); instead of --target/--station-file")
    run.add_argument("--connect", default=None, metavar="EP",
                     help="--farm: the farm's endpoint(s), comma-separated (default "
                          "HIL_ZENOH_CONNECT, else tcp/127.0.0.1:7447)")
    run.add_argument("--fault", action="append", default=[], metavar="SLOT:NAME",
                     help="sim: make slot SLOT's board faulty; NAME is one of "
                          + ", ".join(FAULTS))
    run.add_argument("--batch", type=non_empty, default=None,
                     help="the production batch: record metadata and the records' folder "
                          "--out/BATCH/ (letters, digits, '.', '-', '_'; default the station "
                          "file's, else today's date, UTC)")
    run.add_argument("--station", default=None, help="the station's name (record metadata)")
    run.add_argument("--out", type=Path, default=None,
                     help=f"the records' folder (default {DEFAULT_OUT}/)")
    run.add_argument("--db", default=None, metavar="URL",
                     help="the station database, e.g. postgresql+psycopg://user@host/bringup "
                          f"(default: SQLite, --out/{SQLITE_NAME})")
    run.add_argument("--page", type=tcp_port, default=None, metavar="PORT",
                     help="serve the operator's page on http://127.0.0.1:PORT/ while the "
                          "slots run (0: a free port; the URL is printed)")
    run.add_argument("--page-hold", type=float, default=0.0, metavar="S",
                     help="keep the page up S seconds after the run, for the operator "
                          "(Ctrl-C ends it sooner; default 0)")
    run.add_argument("--limits", default="bringup",
                     help="the procedure's limits (fixtures/limits/NAME.toml or a path; "
                          "default bringup)")
    run.add_argument("--known-serials", type=Path, default=None, metavar="FILE",
                     help="a file of the batch's serial numbers, one a line: any other is "
                          "refused")
    run.add_argument("--serial-pattern", type=regex, default=SERIAL_PATTERN,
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
    report_cli.add_report_parser(sub)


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
    from hil.bringup import procedure, records
    from hil.bringup.plugs import SlotConfig, scan_serials
    from hil.bringup.station import Station, check_serials, default_batch

    station_name, batch = args.station, args.batch
    slot_specs: list[schemas.StationSlot] | None = None
    if args.station_file is not None:
        _, _, sf = fixtures.load("stations", args.station_file, schemas.StationFile)
        slot_specs = list(sf.slot)
        station_name = station_name or sf.station
        batch = batch if batch is not None else sf.batch
    farm = getattr(args, "farm", None)
    if farm is not None:
        slot_specs = _farm_slots(farm, getattr(args, "connect", None), args)
    elif getattr(args, "connect", None):
        raise InputError("--connect: it is the farm's endpoint, for --farm; a zenoh:// "
                         "--target takes ?connect=EP in its URL")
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
    batch = batch if batch else default_batch()
    try:
        records.check_batch_name(batch)
    except ValueError as e:
        raise InputError(f"--batch: {e}") from None
    if args.db is not None:
        _check_db_url(args.db)
    if args.page_hold < 0:
        raise InputError(f"--page-hold {args.page_hold:g}: give seconds >= 0")
    limits = procedure.load_limits(args.limits)
    out = args.out or DEFAULT_OUT
    problem = out_folder_problem(out)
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
    return Station(slots, serials, station=station_name or "station", batch=batch,
                   out_dir=out, db_url=args.db, limits=limits,
                   phase_timeout_s=args.phase_timeout, console=sys.stdout,
                   workers=args.workers)


def _farm_slots(pattern: str, connect: str | None,
                args: argparse.Namespace) -> list[schemas.StationSlot]:
    """One slot per free rig of the farm matching `pattern` (--slots N: the first N), each
    a `zenoh://RIG` target; InputError when there are none, or fewer than --slots."""
    from hil.farm.fuzz import free_rigs

    if args.station_file is not None or args.target != "sim":
        raise InputError("--farm: the slots are the farm's free rigs; drop --target and "
                         "--station-file (or drop --farm)")
    try:
        rigs = [r["name"] for r in free_rigs(pattern, connect)]
    except Exception as e:  # noqa: BLE001 - the farm unreachable, nothing matching: bad input
        raise InputError(str(e)) from None
    if args.slots is not None:
        if args.slots > len(rigs):
            raise InputError(f"--slots {args.slots}: only {len(rigs)} free rig(s) match "
                             f"--farm {pattern} ({', '.join(rigs)})")
        rigs = rigs[:args.slots]
    query = f"?connect={connect}" if connect else ""
    return [schemas.StationSlot(target=f"zenoh://{name}{query}") for name in rigs]


def _check_db_url(url: str) -> None:
    """A --db that is not a database URL SQLAlchemy knows is bad input; whether the database
    answers is found out when the first run is stored (then the run is spooled)."""
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    try:
        make_url(url).get_dialect()
    except (ArgumentError, NoSuchModuleError, ImportError) as e:
        raise InputError(f"--db {url!r}: not a database URL ({e}); give "
                         "sqlite:///path/bringup.sqlite or "
                         "postgresql+psycopg://user@host/dbname") from None


def _hold_page(page: PageServer, seconds: float) -> None:
    if seconds <= 0:
        return
    print(f"operator's page: kept up {seconds:g} s more ({page.url}; Ctrl-C ends it)",
          flush=True)
    try:
        time.sleep(seconds)
    except KeyboardInterrupt:
        pass


def _run(args: argparse.Namespace, stdin: TextIO | None = None) -> int:
    from hil.bringup import web
    from hil.bringup.station import SerialError, aborting_on, quiet_openhtf

    try:
        station = plan(args, stdin or sys.stdin)
    except (InputError, SerialError, fixtures.FixtureError, ValueError) as e:
        print(f"hil bringup run: {e}", file=sys.stderr)
        return 2
    page: PageServer | None = None
    if args.page is not None:
        assert station.status is not None
        try:
            page = web.serve(station.status, args.page)
        except OSError as e:
            print(f"hil bringup run: {e.strerror or e}", file=sys.stderr)
            return 2
        print(f"operator's page: {page.url}", flush=True)
    quiet_openhtf()
    # The station owns SIGINT and SIGTERM while it runs (OpenHTF's own SIGINT handler walks
    # its tests while the slots change them): each running test ends ABORTED with its record.
    try:
        with aborting_on(station, announce=_announce_stop):
            results = station.run()
        aborted = sum(r.outcome == "ABORTED" for r in results)
        passed = sum(r.passed for r in results)
        _print_where(station)
        print(f"{passed} of {len(results) - aborted} board(s) passed"
              + (f", {aborted} aborted (no verdict: test them again)" if aborted else "")
              + f"; records in {station.out_dir / station.batch}/", flush=True)
        if page is not None and not station.aborted:
            _hold_page(page, args.page_hold)
    finally:
        if page is not None:
            page.close()
    if station.aborted:
        return 128 + station.aborted
    return 0 if passed == len(results) else 1


def _announce_stop(signum: int) -> None:
    print(f"hil bringup run: {signal.Signals(signum).name}: stopping the slots (each "
          "running board's record is written as ABORTED)", file=sys.stderr, flush=True)


def _print_where(station: Station) -> None:
    """Where the run's summary and database are, and the runs still to store."""
    from hil.bringup import db as station_db

    if station.summary is not None:
        print(f"batch summary: {station.summary[1]} (and {station.summary[0].name})")
    url = station.db_url or station_db.default_url(station.out_dir)
    print(f"station database: {station_db.describe_url(url)}")
    try:
        waiting = len(station_db.read_spool(station.out_dir))
    except station_db.SpoolError as e:
        print(f"hil bringup run: {e}", file=sys.stderr)
        return
    if waiting:
        print(f"{waiting} run(s) not in the database yet, kept in "
              f"{station_db.spool_path(station.out_dir)}: run `hil bringup db sync --out "
              f"{station.out_dir}"
              + (f" --db {station_db.describe_url(station.db_url)}" if station.db_url else "")
              + "` once it is back", flush=True)
