"""`hil bringup report` and `hil bringup db sync` (docs/bringup.md).

`add_report_parser(subparsers)` registers both under `hil bringup` (its parser module calls
it); `main(argv)` runs them without the rest of the CLI (`python -m hil.bringup.report_cli
report --out out/bringup`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from hil.bringup import db as station_db
from hil.bringup.report import ReportError, build_report, format_text, write_histograms

#: where the station writes its records unless told otherwise
DEFAULT_OUT = Path("out/bringup")


def _db_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"the station's records folder (default {DEFAULT_OUT}); its "
                   f"{station_db.SQLITE_NAME} is the default database")
    p.add_argument("--db", metavar="URL",
                   help="station database URL, e.g. postgresql+psycopg://user@host/bringup "
                   f"(default: sqlite in --out/{station_db.SQLITE_NAME})")


def add_report_parser(sub: Any) -> None:
    """Register `report` and `db` (with `db sync`) on the `hil bringup` subparsers."""
    p = sub.add_parser(
        "report", help="yield, first-pass yield, Cp/Cpk and failed boards from the database",
        description="Read the station database and report: yield per batch (boards whose "
        "last run passed) and first-pass yield (their first run), yield per phase, every "
        "numeric measurement's distribution with Cp/Cpk against its limits (a PNG histogram "
        "each), and the boards that failed with why.")
    _db_args(p)
    p.add_argument("--batch", metavar="B", help="only this batch")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--plots", type=Path, metavar="DIR",
                   help="folder for the histograms (default --out/report[/B])")
    p.add_argument("--no-plots", action="store_true", help="write no histograms")
    p.set_defaults(func=cmd_report)

    d = sub.add_parser("db", help="the station database: store spooled runs",
                       description="Runs that could not be stored (database locked or "
                       "unreachable) wait in the spool next to the records; `sync` stores "
                       "them.")
    dsub = d.add_subparsers(dest="db_command", required=True, metavar="ACTION")
    s = dsub.add_parser("sync", help="store the spooled runs in the database",
                        description="Replay --out's spool into the station database; the "
                        "runs stored leave the spool, the others stay for the next try.")
    _db_args(s)
    s.set_defaults(func=cmd_db_sync)


def _url(args: argparse.Namespace, *, must_exist: bool) -> str:
    if args.db:
        return str(args.db)
    path = Path(args.out) / station_db.SQLITE_NAME
    if must_exist and not path.exists():
        raise ReportError(f"no station database at {path}: give the station's records folder "
                          "with --out, or the database with --db URL")
    return station_db.default_url(Path(args.out))


def cmd_report(args: argparse.Namespace) -> int:
    """`hil bringup report`."""
    try:
        db = station_db.StationDB(_url(args, must_exist=True), retries=2)
        try:
            report = build_report(db, args.batch)
        finally:
            db.close()
    except (ReportError, station_db.DatabaseError) as exc:
        print(f"hil bringup report: {exc}", file=sys.stderr)
        return 2
    if not args.no_plots:
        folder = args.plots or (Path(args.out) / "report" / (args.batch or ""))
        report["plots"] = str(folder)
        report["plot_files"] = [str(p) for p in write_histograms(report, Path(folder))]
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        sys.stdout.write(format_text(report))
    return 0


def cmd_db_sync(args: argparse.Namespace) -> int:
    """`hil bringup db sync`."""
    try:
        db = station_db.StationDB(_url(args, must_exist=False))
        try:
            stored, dup = station_db.sync_spool(db, Path(args.out))
        finally:
            db.close()
    except station_db.SpoolError as exc:
        print(f"hil bringup db sync: {exc}", file=sys.stderr)
        return 2
    except station_db.DatabaseError as exc:
        left = len(station_db.read_spool(Path(args.out)))
        print(f"hil bringup db sync: {exc} ({left} run{'s' if left != 1 else ''} still in "
              f"{station_db.spool_path(Path(args.out))})", file=sys.stderr)
        return 1
    print(f"hil bringup db sync: {stored} run{'s' if stored != 1 else ''} stored"
          + (f", {dup} already there" if dup else "")
          + f" ({station_db.describe_url(db.url)})")
    return 0


def main(argv: list[str] | None = None) -> int:
    """`report` / `db sync` on their own (what `hil bringup` runs for them)."""
    ap = argparse.ArgumentParser(prog="hil bringup", description="bring-up records: report "
                                 "and station database")
    add_report_parser(ap.add_subparsers(dest="command", required=True, metavar="COMMAND"))
    args = ap.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
